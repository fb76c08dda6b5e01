//! A user's own `Model` (tests/own_model: a first-order lag, not part of the project) exported
//! the way the shipped models are: its cdylib invokes `fsmc_fmi_slave::export_fmu!`, the
//! exporter's writer packs it with a modelDescription.xml written from its variable table, and
//! the project's master loads and runs the FMU. The trajectory is checked against the lag's
//! analytic solution.

use fsmc::export::{Binaries, FmuInfo, export_model};
use fsmc::master::{Fmu, LogLevel, LogOutput};
use std::path::PathBuf;
use std::sync::Arc;

/// `liblag.so`, which cargo builds beside the test executables in `deps/` (the crate is a
/// dev-dependency), or one level up (`cargo build` of the workspace).
fn library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    [deps, deps.parent().unwrap()]
        .iter()
        .map(|dir| dir.join("liblag.so"))
        .find(|path| path.is_file())
        .unwrap_or_else(|| panic!("liblag.so beside {} (cargo test builds it)", exe.display()))
}

#[test]
fn a_users_model_exports_and_runs_in_the_master() {
    let dir = std::env::temp_dir().join(format!("fsmc-own-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("Lag.fmu");
    let table = lag::variables();
    let info = FmuInfo {
        model_name: "Lag",
        model_identifier: "Lag",
        guid: lag::GUID,
        description: "first-order lag T dy/dt = k u - y",
        default_experiment: Some((0.0, 2.0, 0.01)),
    };
    let platforms = export_model(
        &info,
        &table,
        "<p>A first-order lag.</p>",
        &Binaries::linux64(&library()),
        &[],
        &out,
    )
    .unwrap();
    assert_eq!(platforms.len(), 1);

    let fmu = Fmu::load(&out).unwrap();
    let description = fmu.description();
    assert_eq!(description.guid, lag::GUID);
    let vr = |name: &str| {
        description
            .variables
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{name} in modelDescription.xml"))
            .value_reference
    };
    let (y, u, tc, k) = (vr("y"), vr("u"), vr("T"), vr("k"));
    assert_eq!(
        (y, u, tc, k),
        (lag::Y, lag::U, lag::TIME_CONSTANT, lag::GAIN)
    );

    let log = Arc::new(LogOutput::new(LogLevel::Warning, Box::new(|_| {})));
    let mut instance = fmu.instantiate("lag", log).unwrap();
    instance.setup_experiment(0.0, Some(2.0)).unwrap();
    instance.set_real(&[tc, k], &[0.25, 3.0]).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.set_real(&[u], &[1.0]).unwrap();
    instance.exit_initialization_mode().unwrap();
    let h = 0.01;
    let mut worst: f64 = 0.0;
    for step in 0..200 {
        let t = step as f64 * h;
        instance.do_step(t, h).unwrap();
        let mut value = [0.0];
        instance.get_real(&[y], &mut value).unwrap();
        // y(t) = k u (1 - exp(-t / T)) for y(0) = 0 and a constant input.
        let exact = 3.0 * (1.0 - (-(t + h) / 0.25f64).exp());
        worst = worst.max((value[0] - exact).abs());
    }
    assert!(
        worst < 1e-12,
        "largest deviation from the analytic lag: {worst:e}"
    );
    // A parameter the model refuses is refused at fmi2ExitInitializationMode.
    instance.reset().unwrap();
    instance.setup_experiment(0.0, None).unwrap();
    instance.set_real(&[tc], &[-1.0]).unwrap();
    instance.enter_initialization_mode().unwrap();
    let e = instance.exit_initialization_mode().unwrap_err().to_string();
    assert!(e.contains("T = -1e0 must be positive"), "{e}");
    drop(instance);
    std::fs::remove_dir_all(dir).unwrap();
}
