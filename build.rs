//! With feature `libsumo`: records the directory of the libpython that pyo3 links
//! against (the interpreter pyo3 found: `PYO3_PYTHON`, an active virtualenv, else
//! `python3` on `PATH`) as the run path of every binary, so `wgc-sumo` and the
//! tests start without `LD_LIBRARY_PATH` when that Python is not a system one.

fn main() {
    #[cfg(feature = "libsumo")]
    {
        let config = pyo3_build_config::get();
        if let (true, Some(dir)) = (config.shared, &config.lib_dir) {
            println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
        }
    }
}
