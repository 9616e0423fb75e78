//! [`Simulation`] over libsumo, in this process: the same observations, in the same
//! order and at the same moments as [`crate::backend::traci::TraciSimulation`], so a run
//! gives the same result through either backend.
//!
//! Per step, a few Python calls besides those for taxis whose subscription changes
//! or that are read in full ([`crate::backend::observe`] says which): subscribe
//! the taxis that departed in the previous step, `simulationStep`, then the
//! simulation's and all subscribed taxis' results (`getAllSubscriptionResults`,
//! one dict), the reservations asked for, the pick-up and occupied fleet lists
//! (`getTaxiFleet`), and after departures the whole fleet. Taxis are listed in the
//! order they were first subscribed, as over TraCI ([`Roster`]); libsumo's dict
//! is sorted by id instead.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use super::error::LibsumoError;
use super::python::import_libsumo;
use crate::backend::observe::{
    self, Reading, Roster, ValueKind, Var, PERSON_VARS, SIM_VARS, TAXI_VARS,
};
use crate::backend::slot::Slot;
use crate::backend::{
    Action, EdgeStats, Observation, ObserveOptions, PersonObs, Readings, Reservation, SimError,
    Simulation, SumoConfig, TaxiObs, TaxiState,
};
use sumo_traci::ids::*;

/// SUMO driven through libsumo in this process.
#[derive(Debug)]
pub struct LibsumoSimulation {
    libsumo: Py<PyModule>,
    /// `libsumo.TraCIException`: SUMO refused one command; the run goes on.
    refused: Py<PyAny>,
    opts: ObserveOptions,
    obs: Observation,
    /// The observed taxis: slots in `obs.taxis`, subscriptions, last states.
    roster: Roster,
    persons: Vec<String>,
    pending_taxis: Vec<String>,
    pending_persons: Vec<String>,
    /// Until `close`; `Drop` closes SUMO otherwise.
    open: bool,
    /// SUMO's version string (`simulation.getVersion`).
    software: String,
    /// Declared last: released after `Drop` has closed SUMO.
    _slot: Slot,
}

fn fatal(py: Python<'_>, call: &str, e: PyErr) -> SimError {
    SimError::failed(LibsumoError::Fatal {
        call: call.into(),
        message: e.value(py).to_string(),
    })
}

fn garbled(call: &str, detail: impl std::fmt::Display) -> SimError {
    SimError::garbled(call, detail)
}

impl LibsumoSimulation {
    /// Starts SUMO in this process with `cfg`'s command line and sets up the
    /// subscriptions. Waits while another libsumo simulation of this process runs.
    /// `cfg.read_timeout` does not apply: there is no socket to wait on.
    pub fn launch(cfg: &SumoConfig, opts: ObserveOptions) -> Result<Self, SimError> {
        // libsumo takes SUMO's command line; its first word only names the program.
        let located = sumo_traci::locate::locate("sumo", cfg.sumo_bin.as_deref())
            .map_err(LibsumoError::from)?;
        let mut argv = vec![located.binary.into_os_string()];
        argv.extend(cfg.args());
        let slot = Slot::acquire();
        Python::with_gil(|py| {
            let libsumo = import_libsumo(py)?;
            let refused = libsumo
                .getattr("TraCIException")
                .map_err(|e| fatal(py, "libsumo.TraCIException", e))?;
            libsumo.call_method1("start", (argv,)).map_err(|e| {
                SimError::failed(LibsumoError::Start {
                    message: e.value(py).to_string(),
                })
            })?;
            let mut sim = LibsumoSimulation {
                libsumo: libsumo.clone().unbind(),
                refused: refused.unbind(),
                opts,
                obs: Observation::default(),
                roster: Roster::new(opts.detail),
                persons: Vec::new(),
                pending_taxis: Vec::new(),
                pending_persons: Vec::new(),
                open: true,
                software: String::new(),
                _slot: slot,
            };
            let m = sim.libsumo.bind(py);
            let sim_vars = SIM_VARS.map(|v| i32::from(v.id));
            call(m, "simulation", "subscribe", (sim_vars,))
                .map_err(|e| fatal(py, "simulation.subscribe", e))?;
            sim.pending_taxis = call(m, "vehicle", "getTaxiFleet", (-1,))
                .and_then(|v| v.extract())
                .map_err(|e| fatal(py, "vehicle.getTaxiFleet", e))?;
            if opts.persons {
                sim.pending_persons = call(m, "person", "getIDList", ())
                    .and_then(|v| v.extract())
                    .map_err(|e| fatal(py, "person.getIDList", e))?;
            }
            sim.obs.time = call(m, "simulation", "getTime", ())
                .and_then(|v| v.extract())
                .map_err(|e| fatal(py, "simulation.getTime", e))?;
            // (API level, "SUMO 1.28.0"), as TraCI's getVersion.
            let (_, software): (i32, String) = call(m, "simulation", "getVersion", ())
                .and_then(|v| v.extract())
                .map_err(|e| fatal(py, "simulation.getVersion", e))?;
            sim.software = software;
            Ok(sim)
        })
    }

    /// A refusal by SUMO, named like the TraCI backend names it; else fatal.
    fn classify(&self, py: Python<'_>, what: String, e: PyErr) -> SimError {
        if e.is_instance(py, self.refused.bind(py)) {
            SimError::Refused {
                what,
                message: e.value(py).to_string(),
            }
        } else {
            fatal(py, &what, e)
        }
    }

    fn step_in(&mut self, py: Python<'_>) -> Result<(), SimError> {
        let m = self.libsumo.bind(py).clone();
        let ids = |vars: &[Var]| vars.iter().map(|v| i32::from(v.id)).collect::<Vec<i32>>();
        let taxi_vars = ids(self.roster.detail().subscribed_vars());
        self.roster.begin_step(&mut self.obs.taxis);
        for t in std::mem::take(&mut self.pending_taxis) {
            match call(&m, "vehicle", "subscribe", (&t, &taxi_vars)) {
                Ok(_) => self.roster.add(&mut self.obs.taxis, t),
                // Arrived already (a taxi that ends within a step).
                Err(e) if e.is_instance(py, self.refused.bind(py)) => {}
                Err(e) => return Err(fatal(py, "vehicle.subscribe", e)),
            }
        }
        let changes: Vec<(usize, bool)> =
            self.roster.subscription_changes(&self.obs.taxis).collect();
        for (k, on) in changes {
            let id = &self.obs.taxis[k].id;
            let r = if on {
                call(&m, "vehicle", "subscribe", (id, &taxi_vars))
            } else {
                call(&m, "vehicle", "unsubscribe", (id,))
            };
            match r {
                Ok(_) => self.roster.set_subscribed(k, on),
                // Gone (its arrival is in this step's list).
                Err(e) if e.is_instance(py, self.refused.bind(py)) => {
                    self.roster.set_subscribed(k, false)
                }
                Err(e) => return Err(fatal(py, "vehicle.subscribe", e)),
            }
        }
        let person_vars = PERSON_VARS.map(|v| i32::from(v.id));
        for p in std::mem::take(&mut self.pending_persons) {
            match call(&m, "person", "subscribe", (&p, &person_vars)) {
                Ok(_) => self.persons.push(p),
                Err(e) if e.is_instance(py, self.refused.bind(py)) => {}
                Err(e) => return Err(fatal(py, "person.subscribe", e)),
            }
        }
        m.call_method0("simulationStep")
            .map_err(|e| fatal(py, "simulationStep", e))?;
        self.read_sim(&m)?;
        self.read_taxis(&m)?;
        if self.opts.persons {
            self.read_persons(&m)?;
        }
        self.read_after_step(&m)
    }

    /// Time and the departed, arrived and teleporting lists.
    fn read_sim(&mut self, m: &Bound<'_, PyModule>) -> Result<(), SimError> {
        let py = m.py();
        let what = "simulation.getSubscriptionResults";
        let res =
            call(m, "simulation", "getSubscriptionResults", ()).map_err(|e| fatal(py, what, e))?;
        let res = res
            .downcast_into::<PyDict>()
            .map_err(|e| garbled(what, e))?;
        read_vars(
            &mut self.obs,
            "the simulation",
            &res,
            &SIM_VARS,
            observe::set_sim_var,
        )
    }

    /// Every subscribed taxi's results into its slot; arrived ones drop out.
    fn read_taxis(&mut self, m: &Bound<'_, PyModule>) -> Result<(), SimError> {
        let py = m.py();
        let what = "vehicle.getAllSubscriptionResults";
        let all =
            call(m, "vehicle", "getAllSubscriptionResults", ()).map_err(|e| fatal(py, what, e))?;
        let all = all
            .downcast_into::<PyDict>()
            .map_err(|e| garbled(what, e))?;
        let detail = self.roster.detail();
        let mut next = 0;
        for (key, vars) in all.iter() {
            let key = key
                .downcast_into::<PyString>()
                .map_err(|e| garbled(what, e))?;
            let id = key.to_str().map_err(|e| garbled(what, e))?;
            let Some(k) = self.roster.slot_from(&self.obs.taxis, id, &mut next) else {
                return Err(garbled(what, format!("vehicle {id:?}, never subscribed")));
            };
            let vars = vars
                .downcast_into::<PyDict>()
                .map_err(|e| garbled(what, e))?;
            let t = &mut self.obs.taxis[k];
            read_vars(
                t,
                &format!("taxi {id}"),
                &vars,
                detail.subscribed_vars(),
                observe::set_taxi_var,
            )?;
            t.read = detail.subscribed_readings();
        }
        self.roster
            .drop_gone(&mut self.obs.taxis, &self.obs.arrived_vehicles);
        Ok(())
    }

    /// `slot`'s four variables by direct getters; SUMO's refusal of one is
    /// [`SimError::Unevaluated`].
    fn read_full(&mut self, m: &Bound<'_, PyModule>, slot: usize) -> Result<(), SimError> {
        let py = m.py();
        let id = self.obs.taxis[slot].id.clone();
        let mut vals: Vec<(u8, Result<Owned, String>)> = Vec::with_capacity(TAXI_VARS.len());
        for spec in &TAXI_VARS {
            let getter = match spec.id {
                VAR_ROAD_ID => "getRoadID",
                VAR_LANEPOSITION => "getLanePosition",
                VAR_ROUTE_INDEX => "getRouteIndex",
                VAR_SPEED => "getSpeed",
                _ => "getDistance",
            };
            let v = match call(m, "vehicle", getter, (&id,)) {
                Ok(v) => Ok(owned(&v, spec, "vehicle getter")?),
                Err(e) if e.is_instance(py, self.refused.bind(py)) => Err(e.value(py).to_string()),
                Err(e) => return Err(fatal(py, getter, e)),
            };
            vals.push((spec.id, v));
        }
        let t = &mut self.obs.taxis[slot];
        let readings = vals
            .iter()
            .map(|(var, v)| Ok((*var, v.as_ref().map(Owned::reading).map_err(Clone::clone))));
        observe::fill(
            t,
            || format!("taxi {id}"),
            readings,
            &TAXI_VARS,
            observe::set_taxi_var,
        )?;
        t.read = Readings::All;
        Ok(())
    }

    fn read_persons(&mut self, m: &Bound<'_, PyModule>) -> Result<(), SimError> {
        let py = m.py();
        let what = "person.getAllSubscriptionResults";
        let all =
            call(m, "person", "getAllSubscriptionResults", ()).map_err(|e| fatal(py, what, e))?;
        let all = all
            .downcast_into::<PyDict>()
            .map_err(|e| garbled(what, e))?;
        self.obs.persons.clear();
        let mut kept = Vec::with_capacity(self.persons.len());
        for id in std::mem::take(&mut self.persons) {
            let Some(vars) = all.get_item(&id).map_err(|e| fatal(py, what, e))? else {
                continue;
            };
            let vars = vars
                .downcast_into::<PyDict>()
                .map_err(|e| garbled(what, e))?;
            self.obs.persons.push(person_from(id.clone(), &vars)?);
            kept.push(id);
        }
        self.persons = kept;
        self.pending_persons
            .extend(self.obs.departed_persons.iter().cloned());
        Ok(())
    }

    /// Reservations, taxi states, the taxis to read in full, and after departures
    /// new taxis to subscribe next step.
    fn read_after_step(&mut self, m: &Bound<'_, PyModule>) -> Result<(), SimError> {
        let py = m.py();
        self.obs.reservations = match self.opts.reservations {
            Some(f) => {
                let what = "person.getTaxiReservations";
                let list = call(m, "person", "getTaxiReservations", (f.0,))
                    .map_err(|e| fatal(py, what, e))?;
                let mut out = Vec::new();
                for r in list.try_iter().map_err(|e| garbled(what, e))? {
                    out.push(reservation_from(&r.map_err(|e| garbled(what, e))?)?);
                }
                out
            }
            None => Vec::new(),
        };
        let fleet = |flag: i32| -> Result<Vec<String>, SimError> {
            call(m, "vehicle", "getTaxiFleet", (flag,))
                .and_then(|v| v.extract())
                .map_err(|e| fatal(py, "vehicle.getTaxiFleet", e))
        };
        let pickup = fleet(TaxiState::Pickup.bits())?;
        let occupied = fleet(TaxiState::Occupied.bits())?;
        self.roster.set_states(
            &mut self.obs.taxis,
            pickup.iter().map(String::as_str),
            occupied.iter().map(String::as_str),
        );
        for k in self.roster.to_read(&self.obs) {
            self.read_full(m, k)?;
        }
        if !self.obs.departed_vehicles.is_empty() {
            let all = fleet(-1)?;
            observe::new_taxis(
                all.iter().map(String::as_str),
                &self.roster,
                &mut self.pending_taxis,
            );
        }
        self.roster.end_step(&self.obs.taxis);
        Ok(())
    }

    /// One action; SUMO's refusal is the inner error.
    fn act(&self, m: &Bound<'_, PyModule>, a: &Action) -> Result<Result<(), SimError>, SimError> {
        let set = |var: u8| command_name("vehicle", "set", var);
        let (what, r) = match a {
            Action::SetRoute { veh, edges } => {
                (set(VAR_ROUTE), call(m, "vehicle", "setRoute", (veh, edges)))
            }
            Action::ChangeTarget { veh, edge } => (
                set(CMD_CHANGETARGET),
                call(m, "vehicle", "changeTarget", (veh, edge)),
            ),
            Action::Resume { veh } => (set(CMD_RESUME), call(m, "vehicle", "resume", (veh,))),
            Action::SetStop { veh, stop } => {
                let flags = if stop.parking {
                    STOP_PARKING
                } else {
                    STOP_DEFAULT
                };
                let args = (veh, &stop.edge, stop.pos, stop.lane, stop.duration, flags);
                (set(CMD_STOP), call(m, "vehicle", "setStop", args))
            }
            Action::DispatchTaxi { veh, reservations } => (
                set(CMD_TAXI_DISPATCH),
                call(m, "vehicle", "dispatchTaxi", (veh, reservations)),
            ),
            Action::RemovePerson { person } => (
                command_name("person", "set", REMOVE),
                call(m, "person", "remove", (person, REMOVE_VAPORIZED)),
            ),
        };
        match r {
            Ok(_) => Ok(Ok(())),
            Err(e) => match self.classify(m.py(), what, e) {
                refused @ SimError::Refused { .. } => Ok(Err(refused)),
                other => Err(other),
            },
        }
    }

    /// A get that SUMO may refuse (unknown object), named as over TraCI.
    fn get<'py, T: FromPyObject<'py>>(
        &self,
        m: &Bound<'py, PyModule>,
        (domain, var): (&str, u8),
        function: &str,
        args: impl IntoPyObject<'py, Target = pyo3::types::PyTuple>,
    ) -> Result<T, SimError> {
        let what = || command_name(domain, "get", var);
        call(m, domain, function, args)
            .map_err(|e| self.classify(m.py(), what(), e))?
            .extract()
            .map_err(|e| garbled(&what(), e))
    }
}

/// `libsumo.<domain>.<function>(*args)`.
fn call<'py>(
    m: &Bound<'py, PyModule>,
    domain: &str,
    function: &str,
    args: impl IntoPyObject<'py, Target = pyo3::types::PyTuple>,
) -> PyResult<Bound<'py, PyAny>> {
    m.getattr(domain)?.call_method1(function, args)
}

/// A value taken out of Python, before it is lent to [`observe::fill`].
enum Owned {
    Str(String),
    Double(f64),
    Int(i32),
    StrList(Vec<String>),
}

impl Owned {
    fn reading(&self) -> Reading<'_> {
        match self {
            Owned::Str(s) => Reading::Str(s),
            Owned::Double(x) => Reading::Double(*x),
            Owned::Int(i) => Reading::Int(*i),
            Owned::StrList(l) => Reading::StrList(l.clone()),
        }
    }
}

/// A Python value as the type `spec` says it is.
fn owned(v: &Bound<'_, PyAny>, spec: &Var, what: &str) -> Result<Owned, SimError> {
    let bad = |e: PyErr| {
        garbled(
            what,
            format!("variable 0x{:02x} ({}): {e}", spec.id, spec.name),
        )
    };
    Ok(match spec.kind {
        ValueKind::Str => Owned::Str(v.extract().map_err(bad)?),
        ValueKind::Double => Owned::Double(v.extract().map_err(bad)?),
        ValueKind::Int => Owned::Int(v.extract().map_err(bad)?),
        ValueKind::StrList => Owned::StrList(v.extract().map_err(bad)?),
    })
}

/// One dict of subscription results into `target` through [`observe::fill`], each
/// value read as `specs` say (a variable missing from the dict is an error there).
fn read_vars<T>(
    target: &mut T,
    object: &str,
    vars: &Bound<'_, PyDict>,
    specs: &[Var],
    set: fn(&mut T, u8, Reading) -> Result<(), SimError>,
) -> Result<(), SimError> {
    let what = "subscription values";
    let mut values = Vec::with_capacity(specs.len());
    for (k, v) in vars.iter() {
        let var: u8 = k.extract().map_err(|e| garbled(what, e))?;
        let spec = specs
            .iter()
            .find(|s| s.id == var)
            .ok_or_else(|| garbled(what, format!("{object}: variable 0x{var:02x}")))?;
        values.push((var, owned(&v, spec, what)?));
    }
    let readings = values.iter().map(|(var, v)| Ok((*var, Ok(v.reading()))));
    observe::fill(target, || object.to_string(), readings, specs, set)
}

fn person_from(id: String, vars: &Bound<'_, PyDict>) -> Result<PersonObs, SimError> {
    let object = format!("person {id}");
    let mut p = observe::unread_person(id);
    read_vars(&mut p, &object, vars, &PERSON_VARS, observe::set_person_var)?;
    Ok(p)
}

/// libsumo's `TraCIReservation` object: the same ten fields as over TraCI.
fn reservation_from(r: &Bound<'_, PyAny>) -> Result<Reservation, SimError> {
    fn field<'py, T: FromPyObject<'py>>(r: &Bound<'py, PyAny>, name: &str) -> Result<T, SimError> {
        r.getattr(name)
            .and_then(|v| v.extract())
            .map_err(|e| garbled("reservation", format!("field {name}: {e}")))
    }
    Ok(Reservation {
        id: field(r, "id")?,
        persons: field(r, "persons")?,
        group: field(r, "group")?,
        from_edge: field(r, "fromEdge")?,
        to_edge: field(r, "toEdge")?,
        depart_pos: field(r, "departPos")?,
        arrival_pos: field(r, "arrivalPos")?,
        depart: field(r, "depart")?,
        reservation_time: field(r, "reservationTime")?,
        state: field(r, "state")?,
    })
}

impl Simulation for LibsumoSimulation {
    fn step(&mut self) -> Result<&Observation, SimError> {
        Python::with_gil(|py| self.step_in(py))?;
        Ok(&self.obs)
    }

    fn observation(&self) -> &Observation {
        &self.obs
    }

    fn read_taxis(&mut self, ids: &[&str]) -> Result<Vec<TaxiObs>, SimError> {
        Python::with_gil(|py| {
            let m = self.libsumo.bind(py).clone();
            let mut out = Vec::with_capacity(ids.len());
            for id in ids {
                let k = self
                    .roster
                    .slot(id)
                    .ok_or_else(|| garbled("read_taxis", format!("taxi {id:?} is not observed")))?;
                self.read_full(&m, k)?;
                out.push(self.obs.taxis[k].clone());
            }
            Ok(out)
        })
    }

    fn apply(&mut self, actions: &[Action]) -> Result<Vec<Result<(), SimError>>, SimError> {
        Python::with_gil(|py| {
            let m = self.libsumo.bind(py);
            actions.iter().map(|a| self.act(m, a)).collect()
        })
    }

    fn vehicle_parameter(&mut self, veh: &str, key: &str) -> Result<String, SimError> {
        Python::with_gil(|py| {
            let m = self.libsumo.bind(py);
            self.get(m, ("vehicle", VAR_PARAMETER), "getParameter", (veh, key))
        })
    }

    fn vehicle_route(&mut self, veh: &str) -> Result<Vec<String>, SimError> {
        Python::with_gil(|py| {
            let m = self.libsumo.bind(py);
            self.get(m, ("vehicle", VAR_EDGES), "getRoute", (veh,))
        })
    }

    fn edge_stats(&mut self, edges: &[String]) -> Result<Vec<EdgeStats>, SimError> {
        Python::with_gil(|py| {
            let m = self.libsumo.bind(py);
            edges
                .iter()
                .map(|e| {
                    Ok(EdgeStats {
                        vehicles: self.get(
                            m,
                            ("edge", LAST_STEP_VEHICLE_NUMBER),
                            "getLastStepVehicleNumber",
                            (e,),
                        )?,
                        mean_speed: self.get(
                            m,
                            ("edge", LAST_STEP_MEAN_SPEED),
                            "getLastStepMeanSpeed",
                            (e,),
                        )?,
                        travel_time: self.get(
                            m,
                            ("edge", VAR_CURRENT_TRAVELTIME),
                            "getTraveltime",
                            (e,),
                        )?,
                    })
                })
                .collect()
        })
    }

    fn time(&self) -> f64 {
        self.obs.time
    }

    fn software(&self) -> String {
        self.software.clone()
    }

    fn close(mut self) -> Result<(), SimError> {
        self.open = false;
        Python::with_gil(|py| {
            self.libsumo
                .bind(py)
                .call_method0("close")
                .map(drop)
                .map_err(|e| fatal(py, "close", e))
        })
    }
}

impl Drop for LibsumoSimulation {
    /// Closes SUMO if the run did not (an error, a panic), so that the next
    /// simulation of this process can start.
    fn drop(&mut self) {
        if self.open {
            self.open = false;
            Python::with_gil(|py| {
                let _ = self.libsumo.bind(py).call_method0("close");
            });
        }
    }
}
