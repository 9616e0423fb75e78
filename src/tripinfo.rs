//! A reader of SUMO's `--tripinfo-output` (a file SUMO writes, we only read): a
//! streaming parser: one `<tripinfo>`
//! per vehicle (with a `<taxi>` child for taxis) and one `<personinfo>` per person
//! (with a `<ride>` child per ride). With `--tripinfo-output.write-unfinished`,
//! vehicles and persons still under way at the end appear with `arrival="-1"`; a
//! passenger no taxi picked up shows `vehicle="NULL"`.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

#[derive(Debug, thiserror::Error)]
pub enum TripinfoError {
    #[error("cannot read tripinfo file {path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("malformed tripinfo XML in {path} at byte {position}: {message}")]
    Xml {
        path: PathBuf,
        position: u64,
        message: String,
    },
    #[error("tripinfo {path} at byte {position}: <{element}> attribute {attribute}={value:?} is not valid")]
    Attribute {
        path: PathBuf,
        position: u64,
        element: &'static str,
        attribute: &'static str,
        value: String,
    },
    #[error("tripinfo {path} at byte {position}: <{element}> lacks attribute {attribute}")]
    Missing {
        path: PathBuf,
        position: u64,
        element: &'static str,
        attribute: &'static str,
    },
}

/// A taxi's `<taxi>` record.
#[derive(Debug, Clone, PartialEq)]
pub struct TaxiInfo {
    /// Customers delivered.
    pub customers: u32,
    /// Metres driven with a customer aboard.
    pub occupied_distance: f64,
    pub occupied_time: f64,
}

/// A vehicle's `<tripinfo>`.
#[derive(Debug, Clone, PartialEq)]
pub struct TripInfo {
    pub id: String,
    pub depart: f64,
    /// `None` when the trip was unfinished at the end.
    pub arrival: Option<f64>,
    pub duration: f64,
    /// Metres driven.
    pub route_length: f64,
    pub taxi: Option<TaxiInfo>,
}

impl TripInfo {
    /// Metres driven without a customer (taxis only).
    pub fn empty_distance(&self) -> Option<f64> {
        self.taxi
            .as_ref()
            .map(|t| (self.route_length - t.occupied_distance).max(0.0))
    }
}

/// One `<ride>` of a person.
#[derive(Debug, Clone, PartialEq)]
pub struct RideInfo {
    /// Seconds from the ride's request to boarding (or to the end, if never picked up).
    pub waiting_time: f64,
    /// The taxi; `None` for `vehicle="NULL"` (never picked up).
    pub vehicle: Option<String>,
    /// Boarding time; `None` if never picked up.
    pub depart: Option<f64>,
    /// Alighting time; `None` if unfinished.
    pub arrival: Option<f64>,
    /// Metres ridden; `None` if never picked up.
    pub route_length: Option<f64>,
}

/// A person's `<personinfo>`.
#[derive(Debug, Clone, PartialEq)]
pub struct PersonInfo {
    pub id: String,
    /// When the person entered the simulation (their request time).
    pub depart: f64,
    pub rides: Vec<RideInfo>,
}

/// A whole tripinfo file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TripInfos {
    pub trips: Vec<TripInfo>,
    pub persons: Vec<PersonInfo>,
}

/// SUMO writes -1 for "did not happen".
fn happened(x: f64) -> Option<f64> {
    (x >= 0.0).then_some(x)
}

struct Ctx<'a> {
    path: &'a Path,
    position: u64,
}

impl Ctx<'_> {
    fn attr(
        &self,
        e: &BytesStart,
        element: &'static str,
        name: &'static str,
    ) -> Result<Option<String>, TripinfoError> {
        let bad = |message: String| TripinfoError::Xml {
            path: self.path.to_path_buf(),
            position: self.position,
            message,
        };
        match e.try_get_attribute(name) {
            Ok(Some(a)) => a
                .unescape_value()
                .map(|v| Some(v.into_owned()))
                .map_err(|err| bad(format!("<{element}> {name}: {err}"))),
            Ok(None) => Ok(None),
            Err(err) => Err(bad(format!("<{element}>: {err}"))),
        }
    }

    fn string(
        &self,
        e: &BytesStart,
        element: &'static str,
        name: &'static str,
    ) -> Result<String, TripinfoError> {
        self.attr(e, element, name)?.ok_or(TripinfoError::Missing {
            path: self.path.to_path_buf(),
            position: self.position,
            element,
            attribute: name,
        })
    }

    fn num<T: std::str::FromStr>(
        &self,
        e: &BytesStart,
        element: &'static str,
        name: &'static str,
    ) -> Result<T, TripinfoError> {
        let v = self.string(e, element, name)?;
        v.trim().parse().map_err(|_| TripinfoError::Attribute {
            path: self.path.to_path_buf(),
            position: self.position,
            element,
            attribute: name,
            value: v,
        })
    }
}

impl TripInfos {
    /// Reads a tripinfo file.
    pub fn load(path: &Path) -> Result<TripInfos, TripinfoError> {
        let file = File::open(path).map_err(|source| TripinfoError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        TripInfos::parse(BufReader::new(file), path)
    }

    /// Parses tripinfo XML from `input`; `path` names it in errors.
    pub fn parse<R: BufRead>(input: R, path: &Path) -> Result<TripInfos, TripinfoError> {
        let mut reader = Reader::from_reader(input);
        let mut buf = Vec::new();
        let mut out = TripInfos::default();
        // Children attach to the record most recently opened.
        let mut open: Option<&'static str> = None;
        // Elements open, and whether there was one: a file cut short at an element
        // boundary is well-formed XML so far, and would read as fewer trips.
        let (mut depth, mut any) = (0usize, false);
        loop {
            let ev = reader
                .read_event_into(&mut buf)
                .map_err(|e| TripinfoError::Xml {
                    path: path.to_path_buf(),
                    position: reader.error_position(),
                    message: e.to_string(),
                })?;
            let cx = Ctx {
                path,
                position: reader.buffer_position(),
            };
            match ev {
                Event::Start(ref e) | Event::Empty(ref e) => {
                    let is_start = matches!(ev, Event::Start(_));
                    depth += usize::from(is_start);
                    any = true;
                    match e.local_name().as_ref() {
                        b"tripinfo" => {
                            const T: &str = "tripinfo";
                            out.trips.push(TripInfo {
                                id: cx.string(e, T, "id")?,
                                depart: cx.num(e, T, "depart")?,
                                arrival: happened(cx.num(e, T, "arrival")?),
                                duration: cx.num(e, T, "duration")?,
                                route_length: cx.num(e, T, "routeLength")?,
                                taxi: None,
                            });
                            open = is_start.then_some(T);
                        }
                        b"personinfo" => {
                            const P: &str = "personinfo";
                            out.persons.push(PersonInfo {
                                id: cx.string(e, P, "id")?,
                                depart: cx.num(e, P, "depart")?,
                                rides: Vec::new(),
                            });
                            open = is_start.then_some(P);
                        }
                        b"taxi" if open == Some("tripinfo") => {
                            const X: &str = "taxi";
                            let info = TaxiInfo {
                                customers: cx.num(e, X, "customers")?,
                                occupied_distance: cx.num(e, X, "occupiedDistance")?,
                                occupied_time: cx.num(e, X, "occupiedTime")?,
                            };
                            if let Some(t) = out.trips.last_mut() {
                                t.taxi = Some(info);
                            }
                        }
                        b"ride" if open == Some("personinfo") => {
                            const R: &str = "ride";
                            let vehicle = cx.string(e, R, "vehicle")?;
                            let length: f64 = cx.num(e, R, "routeLength")?;
                            let ride = RideInfo {
                                waiting_time: cx.num(e, R, "waitingTime")?,
                                vehicle: (vehicle != "NULL").then_some(vehicle),
                                depart: happened(cx.num(e, R, "depart")?),
                                arrival: happened(cx.num(e, R, "arrival")?),
                                route_length: happened(length),
                            };
                            if let Some(p) = out.persons.last_mut() {
                                p.rides.push(ride);
                            }
                        }
                        _ => {}
                    }
                }
                Event::End(ref e) => {
                    depth = depth.saturating_sub(1);
                    if matches!(e.local_name().as_ref(), b"tripinfo" | b"personinfo") {
                        open = None;
                    }
                }
                Event::Eof if depth > 0 || !any => {
                    return Err(TripinfoError::Xml {
                        path: path.to_path_buf(),
                        position: reader.buffer_position(),
                        message: if any {
                            format!(
                                "the file ends with {depth} element(s) still open (truncated: \
did SUMO finish writing it?)"
                            )
                        } else {
                            "it holds no XML element (empty: did SUMO write it?)".into()
                        },
                    })
                }
                Event::Eof => break,
                _ => {}
            }
            buf.clear();
        }
        Ok(out)
    }

    pub fn person(&self, id: &str) -> Option<&PersonInfo> {
        self.persons.iter().find(|p| p.id == id)
    }

    pub fn trip(&self, id: &str) -> Option<&TripInfo> {
        self.trips.iter().find(|t| t.id == id)
    }
}
