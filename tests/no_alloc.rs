//! No heap allocation in `fmi2SetReal` / `fmi2DoStep` / `fmi2GetReal` after
//! initialization, for the FSMC and the Plant FMU. A counting global allocator counts the
//! allocations made on this test's thread while the FMI calls run.
//!
//! The FMUs are exported here from `fmu/*.toml` (with the `libfsmc.so` cargo builds beside
//! the test binary), extracted with the master's extractor for a real resources directory,
//! and driven through the FMI functions emitted into this test by `export_fmu!` (tests/common/fmu.rs).

use std::ffi::{CString, c_void};

#[path = "common/fmu.rs"]
mod fmu;
use fmu::{
    Fmi2CallbackFunctions, Fmi2CallbackLogger, Fmi2Component, Fmi2ComponentEnvironment, Fmi2Status,
    Fmi2String, fmi2DoStep, fmi2EnterInitializationMode, fmi2ExitInitializationMode,
    fmi2FreeInstance, fmi2GetReal, fmi2Instantiate, fmi2SetReal, fmi2SetupExperiment,
    fmi2Terminate,
};
use fsmc::master::Fmu;
use fsmc::models::DesignFile;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

/// A host logger that ignores messages (declared without the variadic tail, as the master's).
extern "C" fn logger(
    _environment: Fmi2ComponentEnvironment,
    _instance: Fmi2String,
    _status: Fmi2Status,
    _category: Fmi2String,
    _message: Fmi2String,
) {
}

unsafe extern "C" {
    fn calloc(nobj: usize, size: usize) -> *mut c_void;
    fn free(pointer: *mut c_void);
}
unsafe extern "C" fn allocate(nobj: usize, size: usize) -> *mut c_void {
    // SAFETY: calloc has no preconditions.
    unsafe { calloc(nobj.max(1), size.max(1)) }
}
unsafe extern "C" fn release(pointer: *mut c_void) {
    // SAFETY: only pointers from `allocate` or NULL come back.
    unsafe { free(pointer) }
}

fn callbacks() -> Fmi2CallbackFunctions {
    let logger: extern "C" fn(
        Fmi2ComponentEnvironment,
        Fmi2String,
        Fmi2Status,
        Fmi2String,
        Fmi2String,
    ) = logger;
    Fmi2CallbackFunctions {
        // SAFETY: on x86_64 System V / AArch64 Linux the five fixed arguments of a variadic
        // call are passed as for this non-variadic prototype; no variadic argument is read.
        logger: unsafe {
            std::mem::transmute::<*const (), Fmi2CallbackLogger>(logger as *const ())
        },
        allocate_memory: Some(allocate),
        free_memory: Some(release),
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }
}

/// Exports `fmu/<name>.toml` into `dir` and loads it (extracting it for its resources).
fn exported(name: &str, dir: &std::path::Path) -> Fmu {
    let design = DesignFile::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("fmu/{name}.toml")),
    )
    .expect("design file");
    let library = fsmc::export::find_library().expect("libfsmc.so beside the test binary");
    let path = dir.join(format!("{name}.fmu"));
    fsmc::export::export_fmu(&design, &library, &path).expect("export");
    Fmu::load(&path).expect("load the exported FMU")
}

/// Instantiates, initializes and steps a few times, then counts the allocations of `rounds`
/// rounds of SetReal(inputs) + DoStep + GetReal(outputs): the totals per function.
fn count_for(fmu: &Fmu, inputs: &[&str], outputs: &[&str], rounds: usize) -> [u64; 3] {
    let description = fmu.description();
    let vr = |name: &str| {
        description
            .variable(name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .value_reference
    };
    let input_vrs: Vec<u32> = inputs.iter().map(|n| vr(n)).collect();
    let output_vrs: Vec<u32> = outputs.iter().map(|n| vr(n)).collect();
    let mut input_values = vec![0.1; input_vrs.len()];
    let mut output_values = vec![0.0; output_vrs.len()];
    let callbacks = callbacks();
    let name = CString::new(description.model_identifier.as_str()).unwrap();
    let guid = CString::new(description.guid.as_str()).unwrap();
    let resources = CString::new(fmu.resource_uri()).unwrap();
    let h = 1e-3;
    let mut t = 0.0;
    // SAFETY: valid NUL-terminated strings for the call, callbacks that outlive the instance,
    // arrays of the lengths passed, one live component freed once.
    unsafe {
        let c: Fmi2Component = fmi2Instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            resources.as_ptr(),
            &callbacks,
            0,
            0,
        );
        assert!(!c.is_null(), "fmi2Instantiate failed");
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(c), 0);
        assert_eq!(fmi2ExitInitializationMode(c), 0);
        // Allocations of [fmi2SetReal, fmi2DoStep, fmi2GetReal] in one round.
        let mut round = |t: &mut f64, k: usize| {
            input_values[0] = 0.1 + 1e-3 * k as f64;
            let mut status = [0; 3];
            let counts = [
                allocations(|| {
                    status[0] = fmi2SetReal(
                        c,
                        input_vrs.as_ptr(),
                        input_vrs.len(),
                        input_values.as_ptr(),
                    )
                }),
                allocations(|| status[1] = fmi2DoStep(c, *t, h, 1)),
                allocations(|| {
                    status[2] = fmi2GetReal(
                        c,
                        output_vrs.as_ptr(),
                        output_vrs.len(),
                        output_values.as_mut_ptr(),
                    )
                }),
            ];
            assert_eq!(status, [0, 0, 0]);
            *t += h;
            counts
        };
        for k in 0..5 {
            round(&mut t, k);
        }
        let mut count = [0; 3];
        for k in 0..rounds {
            let counts = round(&mut t, k);
            for (total, n) in count.iter_mut().zip(counts) {
                *total += n;
            }
        }
        assert!(output_values.iter().all(|v| v.is_finite()));
        assert_eq!(fmi2Terminate(c), 0);
        fmi2FreeInstance(c);
        count
    }
}

#[test]
fn fmi_calls_do_not_allocate_after_initialization() {
    let dir = std::env::temp_dir().join(format!("fsmc-no-alloc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The counter works: a Vec allocates.
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))), 1);

    let fsmc = exported("FSMC", &dir);
    let fsmc_count = count_for(
        &fsmc,
        &["x[1]", "x[2]", "x_ref[1]", "x_ref[2]"],
        &["u", "omega", "sigma_hat", "d_hat"],
        10_000,
    );
    let plant = exported("Plant", &dir);
    let plant_count = count_for(&plant, &["u", "d_ext"], &["x[1]", "x[2]", "d"], 10_000);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(
        (fsmc_count, plant_count),
        ([0; 3], [0; 3]),
        "heap allocations in 10 000 rounds of [fmi2SetReal, fmi2DoStep, fmi2GetReal] (FSMC, Plant)"
    );
}
