//! What the controller reads from a `.sumocfg`: the network it names. The routes
//! come from the scenario, so route files in the config are reported, not used.

use std::path::{Path, PathBuf};

use quick_xml::events::Event;
use quick_xml::Reader;

use super::RunError;

/// The parts of a SUMO configuration the controller uses.
#[derive(Debug, Clone, PartialEq)]
pub struct SumoCfg {
    pub path: PathBuf,
    /// The `net-file`, resolved against the config's folder.
    pub net_file: PathBuf,
    /// `route-files` named in the config (ignored by runs; they bring their own).
    pub route_files: Vec<PathBuf>,
}

impl SumoCfg {
    pub fn read(path: &Path) -> Result<SumoCfg, RunError> {
        let text = std::fs::read_to_string(path).map_err(|source| RunError::Io {
            what: "SUMO configuration",
            path: path.to_path_buf(),
            source,
        })?;
        let cfg = SumoCfg::parse(&text, path)?;
        if !cfg.net_file.exists() {
            return Err(RunError::Config {
                path: path.to_path_buf(),
                message: format!("its net-file {} does not exist", cfg.net_file.display()),
            });
        }
        Ok(cfg)
    }

    /// Parses the text of the configuration at `path` (which only names it and
    /// resolves its file names); no file is read.
    pub fn parse(text: &str, path: &Path) -> Result<SumoCfg, RunError> {
        let dir = path.parent().unwrap_or(Path::new("."));
        let bad = |message: String| RunError::Config {
            path: path.to_path_buf(),
            message,
        };
        let mut reader = Reader::from_str(text);
        let (mut net, mut routes) = (None, Vec::new());
        let mut root_seen = false;
        let mut depth = 0usize;
        loop {
            let event = reader.read_event();
            match &event {
                Ok(Event::Start(_)) => depth += 1,
                Ok(Event::End(_)) => depth = depth.saturating_sub(1),
                _ => {}
            }
            match event {
                Ok(Event::Start(e)) | Ok(Event::Empty(e)) => {
                    let name = e.name().as_ref().to_vec();
                    if !root_seen {
                        root_seen = true;
                        // SUMO writes `<configuration>`; older files say `<sumoConfiguration>`.
                        if name != b"configuration" && name != b"sumoConfiguration" {
                            return Err(bad(format!(
                                "is not a SUMO configuration: its root element is <{}>, not <configuration>",
                                String::from_utf8_lossy(&name)
                            )));
                        }
                    }
                    if name != b"net-file" && name != b"route-files" {
                        continue;
                    }
                    for a in e.attributes() {
                        let a = a.map_err(|err| bad(format!("bad attribute: {err}")))?;
                        if a.key.as_ref() != b"value" {
                            continue;
                        }
                        let v = a
                            .unescape_value()
                            .map_err(|err| bad(format!("bad attribute value: {err}")))?;
                        let files = v.split(',').map(str::trim).filter(|s| !s.is_empty());
                        if name == b"net-file" {
                            net = files.map(|f| dir.join(f)).next();
                        } else {
                            routes.extend(files.map(|f| dir.join(f)));
                        }
                    }
                }
                Ok(Event::Eof) if depth > 0 => {
                    return Err(bad(format!(
                    "malformed XML: the file ends with {depth} element(s) still open (truncated?)"
                )))
                }
                Ok(Event::Eof) => break,
                Ok(_) => {}
                Err(err) => {
                    return Err(bad(format!(
                        "malformed XML at byte {}: {err}",
                        reader.error_position()
                    )))
                }
            }
        }
        if !root_seen {
            return Err(bad(
                "is not a SUMO configuration: it holds no XML element (empty, or not XML)".into(),
            ));
        }
        let net_file = net.ok_or_else(|| bad("names no <net-file value=\"...\"/>".into()))?;
        Ok(SumoCfg {
            path: path.to_path_buf(),
            net_file,
            route_files: routes,
        })
    }
}

/// The network an input names: a `.sumocfg`'s net-file, or the input itself (a
/// `.net.xml` or `.net.xml.gz`).
pub fn network_file(input: &Path) -> Result<PathBuf, RunError> {
    if input.extension().is_some_and(|e| e == "sumocfg") {
        Ok(SumoCfg::read(input)?.net_file)
    } else {
        Ok(input.to_path_buf())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_net_file_relative_to_the_config() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("n.net.xml"), "<net/>").unwrap();
        let cfg = dir.path().join("a.sumocfg");
        std::fs::write(
            &cfg,
            r#"<configuration><input><net-file value="n.net.xml"/><route-files value="r1.xml, r2.xml"/></input></configuration>"#,
        )
        .unwrap();
        let c = SumoCfg::read(&cfg).unwrap();
        assert_eq!(c.net_file, dir.path().join("n.net.xml"));
        assert_eq!(c.route_files.len(), 2);
        assert_eq!(network_file(&cfg).unwrap(), dir.path().join("n.net.xml"));
        let net = dir.path().join("x.net.xml.gz");
        assert_eq!(network_file(&net).unwrap(), net);
    }

    #[test]
    fn errors_name_the_file_and_the_problem() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("nope.sumocfg");
        let e = SumoCfg::read(&missing).unwrap_err().to_string();
        assert!(e.contains("nope.sumocfg"), "{e}");
        let cfg = dir.path().join("b.sumocfg");
        std::fs::write(&cfg, "<configuration><input/></configuration>").unwrap();
        assert!(SumoCfg::read(&cfg)
            .unwrap_err()
            .to_string()
            .contains("net-file"));
        std::fs::write(
            &cfg,
            r#"<configuration><net-file value="x.net.xml"/></configuration>"#,
        )
        .unwrap();
        assert!(SumoCfg::read(&cfg)
            .unwrap_err()
            .to_string()
            .contains("does not exist"));
        std::fs::write(&cfg, "<configuration><input></configuration>").unwrap();
        assert!(SumoCfg::read(&cfg)
            .unwrap_err()
            .to_string()
            .contains("malformed"));
    }
}
