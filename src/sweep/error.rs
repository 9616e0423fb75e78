use std::path::PathBuf;

/// Why a sweep, or one of its runs, could not go on.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("cannot read {path}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write {path}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path} is not a run spec: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("run {id}: {message}")]
    BadSpec { id: String, message: String },
    #[error("two runs of the sweep would write to {dir} ({id})")]
    DuplicateRun { id: String, dir: PathBuf },
    #[error("cannot start {exe} for run {id}")]
    Spawn {
        exe: PathBuf,
        id: String,
        #[source]
        source: std::io::Error,
    },
    #[error("a sweep needs at least one run")]
    Empty,
    #[error("{dir} is not a sweep directory (it has no sweep.json)")]
    NotASweep { dir: PathBuf },
    #[error("{option}: {message}")]
    SlurmOption { option: String, message: String },
    #[error("cannot use {path} in a Slurm job script: {why}")]
    SlurmPath { path: PathBuf, why: String },
    #[error("{command} failed: {message}")]
    Slurm { command: String, message: String },
    #[error("{} holds a result this build cannot read ({message}); it may be a finished run of another version of wgc-sumo: move it away (the run is then run again) or use the build that wrote it", path.display())]
    BadResult { path: PathBuf, message: String },
    #[error("{} is torn: {message}", path.display())]
    TornResult { path: PathBuf, message: String },
    #[error("{flag} {message}")]
    BadRequest { flag: &'static str, message: String },
}
