//! Reading numbers back out of a report (its HTML, or the DOM a browser dumps), and
//! comparing them with the file they came from.

#![allow(dead_code)]

/// Undoes the escaping of attribute values.
pub fn unescape(s: &str) -> String {
    s.replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
}

fn attr(tag: &str, name: &str) -> Option<String> {
    let pat = format!("{name}=\"");
    let at = tag.find(&pat)? + pat.len();
    let len = tag[at..].find('"')?;
    Some(unescape(&tag[at..at + len]))
}

/// Every element carrying both `data-key` and `data-value`: (key, value, text).
pub fn data_cells(html: &str) -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find("<td ") {
        rest = &rest[i..];
        let Some(close) = rest.find('>') else { break };
        let tag = &rest[..close];
        let after = &rest[close + 1..];
        let text = after.split("</td>").next().unwrap_or("").to_string();
        if let (Some(k), Some(v)) = (attr(tag, "data-key"), attr(tag, "data-value")) {
            out.push((k, v, unescape(&text)));
        }
        rest = after;
    }
    out
}

/// `href`s of links with the given class (any class when `None`).
pub fn links(html: &str, class: Option<&str>) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find("<a ") {
        rest = &rest[i..];
        let Some(close) = rest.find('>') else { break };
        let tag = &rest[..close];
        if class.map_or(true, |c| attr(tag, "class").as_deref() == Some(c)) {
            if let Some(h) = attr(tag, "href") {
                out.push(h);
            }
        }
        rest = &rest[close..];
    }
    out
}

/// Checks every `data-key` cell against `summary.json`: the value the page carries
/// is the file's, and the text shown is that value rounded. Returns how many.
pub fn check_against_summary(html: &str, summary: &serde_json::Value) -> usize {
    let cells = data_cells(html);
    for (key, value, text) in &cells {
        let want = summary
            .pointer(&format!("/{}", key.replace('.', "/")))
            .unwrap_or_else(|| panic!("{key} is not in summary.json"));
        match want {
            serde_json::Value::Number(n) => {
                let got: f64 = value.parse().unwrap_or_else(|_| panic!("{key}: {value}"));
                assert_eq!(Some(got), n.as_f64(), "{key}");
                let shown: f64 = text
                    .trim()
                    .parse()
                    .unwrap_or_else(|_| panic!("{key}: shown {text:?}"));
                let digits = text.trim().split('.').nth(1).map_or(0, str::len);
                let tol = 0.5 * 10f64.powi(-(digits as i32)) + 1e-9;
                assert!(
                    (shown - got).abs() <= tol,
                    "{key}: shown {shown}, file {got}"
                );
            }
            serde_json::Value::Null => {
                assert_eq!(value, "null", "{key}");
                assert_eq!(text.trim(), "–", "{key}");
            }
            other => assert_eq!(
                value,
                &other.to_string().trim_matches('"').to_string(),
                "{key}"
            ),
        }
    }
    cells.len()
}
