//! Bad arguments and bad values through the `extern "C"` functions: each gives fmi2Error and a
//! logged reason naming the function (and the variable, where there is one); none crashes and
//! none produces a NaN output.

mod common;

use common::fmu::*;
use common::*;
use fsmc::models::DesignFile;
use std::ffi::CString;

fn initialized(fx: &Fixture) -> Inst {
    let mut i = fx.instantiate("inputs");
    i.init(0.0);
    i
}

fn assert_error(inst: &Inst, status: u32, needles: &[&str]) {
    let log = inst.last_log();
    assert_eq!(status, ERROR, "{log}");
    for n in needles {
        assert!(log.contains(n), "{n:?} not in {log:?}");
    }
    assert!(
        log.contains(" 3 logStatusError: "),
        "status/category: {log}"
    );
}

#[test]
fn null_arrays_with_positive_length() {
    let fx = Fixture::new("FSMC");
    let vr = [fx.vr("x[1]")];
    let v = [0.0];
    let k = [0];
    type Call<'a> = (&'a str, Box<dyn Fn(&Inst) -> u32 + 'a>);
    // SAFETY (in each closure): the FMU must refuse the NULL arrays before reading them.
    let calls: Vec<Call> = vec![
        (
            "fmi2GetReal: vr is NULL",
            Box::new(|i: &Inst| unsafe {
                fmi2GetReal(i.c, std::ptr::null(), 1, v.as_ptr() as *mut f64)
            }),
        ),
        (
            "fmi2GetReal: value is NULL",
            Box::new(|i: &Inst| unsafe { fmi2GetReal(i.c, vr.as_ptr(), 1, std::ptr::null_mut()) }),
        ),
        (
            "fmi2SetReal: vr is NULL",
            Box::new(|i: &Inst| unsafe { fmi2SetReal(i.c, std::ptr::null(), 1, v.as_ptr()) }),
        ),
        (
            "fmi2SetReal: value is NULL",
            Box::new(|i: &Inst| unsafe { fmi2SetReal(i.c, vr.as_ptr(), 1, std::ptr::null()) }),
        ),
        (
            "fmi2GetInteger: value is NULL",
            Box::new(|i: &Inst| unsafe {
                fmi2GetInteger(i.c, vr.as_ptr(), 1, std::ptr::null_mut())
            }),
        ),
        (
            "fmi2SetInteger: vr is NULL",
            Box::new(|i: &Inst| unsafe { fmi2SetInteger(i.c, std::ptr::null(), 2, k.as_ptr()) }),
        ),
        (
            "fmi2GetBoolean: value is NULL",
            Box::new(|i: &Inst| unsafe {
                fmi2GetBoolean(i.c, vr.as_ptr(), 1, std::ptr::null_mut())
            }),
        ),
        (
            "fmi2SetBoolean: vr is NULL",
            Box::new(|i: &Inst| unsafe { fmi2SetBoolean(i.c, std::ptr::null(), 1, k.as_ptr()) }),
        ),
        (
            "fmi2GetString: value is NULL",
            Box::new(|i: &Inst| unsafe {
                fmi2GetString(i.c, vr.as_ptr(), 1, std::ptr::null_mut())
            }),
        ),
        (
            "fmi2SetString: value is NULL",
            Box::new(|i: &Inst| unsafe { fmi2SetString(i.c, vr.as_ptr(), 1, std::ptr::null()) }),
        ),
        (
            "fmi2SetDebugLogging: categories is NULL",
            Box::new(|i: &Inst| unsafe { fmi2SetDebugLogging(i.c, 1, 3, std::ptr::null()) }),
        ),
        (
            "fmi2GetRealStatus: value is NULL",
            Box::new(|i: &Inst| unsafe { fmi2GetRealStatus(i.c, 2, std::ptr::null_mut()) }),
        ),
        (
            "fmi2GetFMUstate: FMUstate is NULL",
            Box::new(|i: &Inst| unsafe { fmi2GetFMUstate(i.c, std::ptr::null_mut()) }),
        ),
        (
            "fmi2SetFMUstate: FMUstate is NULL",
            Box::new(|i: &Inst| unsafe { fmi2SetFMUstate(i.c, std::ptr::null_mut()) }),
        ),
        (
            "fmi2SerializedFMUstateSize: size is NULL",
            Box::new(|i: &Inst| unsafe {
                let mut s = std::ptr::null_mut();
                assert_eq!(fmi2GetFMUstate(i.c, &mut s), OK);
                fmi2SerializedFMUstateSize(i.c, s, std::ptr::null_mut())
            }),
        ),
        (
            "fmi2DeSerializeFMUstate: serializedState is NULL",
            Box::new(|i: &Inst| unsafe {
                let mut s = std::ptr::null_mut();
                fmi2DeSerializeFMUstate(i.c, std::ptr::null(), 100, &mut s)
            }),
        ),
    ];
    for (needle, f) in &calls {
        let inst = initialized(&fx);
        let status = f(&inst);
        assert_error(&inst, status, &[needle]);
    }
}

#[test]
fn unknown_value_references() {
    let fx = Fixture::new("FSMC");
    let n = fx.names.len() as u32;
    for vr in [n, n + 1, 1000, u32::MAX] {
        let mut inst = initialized(&fx);
        let mut out = [0.0];
        let status = inst.get(&[vr], &mut out);
        assert_error(
            &inst,
            status,
            &["fmi2GetReal", &format!("unknown value reference {vr}")],
        );
        let mut inst = initialized(&fx);
        let status = inst.set(&[vr], &[1.0]);
        assert_error(
            &inst,
            status,
            &["fmi2SetReal", &format!("unknown value reference {vr}")],
        );
    }
}

#[test]
fn set_real_on_outputs_and_fixed_parameters() {
    let fx = Fixture::new("FSMC");
    for name in ["u", "omega", "sigma_hat", "d_hat"] {
        for initialize in [false, true] {
            let mut inst = fx.instantiate("outputs");
            if initialize {
                inst.init(0.0);
            }
            let status = inst.set(&[fx.vr(name)], &[1.0]);
            assert_error(&inst, status, &["fmi2SetReal", name, "cannot be set"]);
        }
    }
    for name in ["lambda", "epsilon", "B[1]", "C[2]", "A[1,1]"] {
        let mut inst = initialized(&fx);
        let status = inst.set(&[fx.vr(name)], &[1.0]);
        assert_error(
            &inst,
            status,
            &["fmi2SetReal", name, "fixed parameter", "StepComplete"],
        );
        // Before initialization it is allowed.
        let mut inst = fx.instantiate("params");
        assert_eq!(inst.set(&[fx.vr(name)], &[1.0]), OK, "{}", inst.log_text());
    }
}

#[test]
fn step_size_and_communication_point() {
    let fx = Fixture::new("Plant");
    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY, -0.0] {
        let mut inst = initialized(&fx);
        let status = inst.step(0.0, h);
        assert_error(&inst, status, &["fmi2DoStep", "step size"]);
    }
    for t in [1e-3, -1e-3, 0.5, f64::NAN] {
        let mut inst = initialized(&fx);
        let status = inst.step(t, 1e-3);
        assert_error(&inst, status, &["fmi2DoStep", "communication point"]);
    }
    // Within tolerance: the k·h jitter fmpy produces (~1e-17) and accumulated t += h.
    let mut inst = initialized(&fx);
    let mut t = 0.0;
    for k in 0..1000 {
        let h = 1e-3;
        let jittered = if k % 2 == 0 { k as f64 * h } else { t };
        assert_eq!(inst.step(jittered, h), OK, "step {k}: {}", inst.log_text());
        t += h;
    }
}

/// `status` of `fmi2DoStep(t, h)` on `inst`, or a panic when it has not returned within 20 s
/// (the stuck thread is left behind; the test process ends with the test run).
fn step_within_20_s(inst: Inst, t: f64, h: f64) -> (Inst, u32) {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut inst = inst;
        let status = inst.step(t, h);
        let _ = tx.send((inst, status));
    });
    rx.recv_timeout(std::time::Duration::from_secs(20))
        .unwrap_or_else(|_| panic!("fmi2DoStep(h = {h:e}) did not return within 20 s"))
}

/// A step that cannot be taken within `WORK_BUDGET` operations, or whose result leaves the
/// range of f64, is refused with fmi2Error and the reason, so that fmi2DoStep returns for every
/// finite h: without the bound, ceil(h / substep) RK4 substeps for h = 4.6e93 (an input `cargo
/// fuzz run fmi_calls` found) would never end. The Plant's exact step refuses these steps
/// because exp(A·h) overflows; REMUS (RK4) because of the substeps.
#[test]
fn a_step_needing_too_many_substeps_is_refused() {
    let plant = Fixture::new("Plant");
    let remus = Fixture::new("RemusSteering");
    for (fx, h, reason) in [
        (&plant, 4.621208783527672e93, "not finite"),
        (&plant, 1e12, "not finite"),
        (&plant, f64::MAX, "not finite"),
        (&remus, 1e93, "substeps"),
        (&remus, 1e6, "substeps"),
    ] {
        let (inst, status) = step_within_20_s(initialized(fx), 0.0, h);
        assert_error(&inst, status, &["fmi2DoStep", reason, "shorter"]);
        // Nothing was integrated: after a reset the instance steps normally.
        let mut inst = inst;
        assert_eq!(inst.reset(), OK);
        inst.init(0.0);
        assert_eq!(inst.step(0.0, 1e-3), OK, "{}", inst.log_text());
    }
    // The exact step does not use internal_step: a tiny one changes nothing.
    let mut inst = plant.instantiate("tiny internal step");
    assert_eq!(inst.set(&[plant.vr("internal_step")], &[1e-300]), OK);
    inst.init(0.0);
    let (inst, status) = step_within_20_s(inst, 0.0, 1e-3);
    assert_eq!(status, OK, "{}", inst.log_text());
    // Long steps still run: REMUS 10 s at the 1 ms default is 10⁴ substeps; the Plant's
    // exact step over 10 s and 100 s is one exponential each (e^200 ≈ 7e86 is finite).
    for (fx, h) in [(&plant, 10.0), (&remus, 10.0), (&plant, 100.0)] {
        let (inst, status) = step_within_20_s(initialized(fx), 0.0, h);
        assert_eq!(status, OK, "h = {h}: {}", inst.log_text());
    }
}

#[test]
fn nan_and_inf_inputs_and_parameters() {
    for (id, names) in [
        ("FSMC", vec!["x[1]", "x_ref[2]", "lambda", "B[1]"]),
        ("Plant", vec!["u", "d_ext", "x0[1]", "A[2,1]"]),
    ] {
        let fx = Fixture::new(id);
        for name in names {
            let vr = fx.vr(name);
            let is_input = fx.inputs.contains(&vr);
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut inst = fx.instantiate("nan");
                if is_input {
                    inst.init(0.0);
                }
                let status = inst.set(&[vr], &[bad]);
                assert_error(&inst, status, &["fmi2SetReal", name, "not finite"]);
                // The rejected value changed nothing: after a reset every output is finite.
                assert_eq!(inst.reset(), OK);
                inst.init(0.0);
                let outs = fx.outputs.clone();
                assert!(inst.get_vec(&outs).iter().all(|v| v.is_finite()));
            }
        }
    }
}

/// Parameter sets that fail the design validation of `control::design`: fmi2Error at
/// fmi2ExitInitializationMode with the validation message.
#[test]
fn invalid_designs_fail_at_exit_initialization() {
    let fx = Fixture::new("FSMC");
    // The paper's plant: A = [[2, 0], [1, 0]], B = (1, 0), C = (1, 1): CB = 1.
    // C = (0, 1) gives CB = 0; B = (0, 0) gives CB = 0 too.
    let cases: &[(&[(&str, f64)], &str)] = &[
        (&[("C[1]", 0.0)], "C*B"),
        (&[("B[1]", 0.0)], "C*B"),
        (&[("epsilon", -0.5)], "epsilon"),
        (&[("epsilon", 0.0)], "epsilon"),
        (&[("lambda", -2.0)], "lambda"),
    ];
    for (sets, needle) in cases {
        let mut inst = fx.instantiate("design");
        for (name, value) in *sets {
            assert_eq!(inst.set(&[fx.vr(name)], &[*value]), OK);
        }
        assert_eq!(inst.setup(0.0), OK);
        assert_eq!(inst.enter(), OK);
        let status = inst.exit();
        assert_error(
            &inst,
            status,
            &["fmi2ExitInitializationMode", "invalid parameters", needle],
        );
        // A getter in the Error state returns no NaN either.
        let outs = fx.outputs.clone();
        let mut v = vec![0.0; outs.len()];
        assert_eq!(inst.get(&outs, &mut v), OK);
        assert!(v.iter().all(|x| x.is_finite()), "{v:?}");
        // Reset and a valid run work.
        assert_eq!(inst.reset(), OK);
        inst.init(0.0);
    }
}

#[test]
fn instantiate_refuses_missing_or_malformed_resources() {
    let fx = Fixture::new("FSMC");
    // No resources directory / no design.toml in it.
    let empty = temp_dir("no-design");
    let uri = file_uri(&empty);
    let log = Inst::with(&fx.guid, Some(&uri), "missing")
        .err()
        .expect("NULL");
    assert!(
        log.contains("fmi2Instantiate") && log.contains("cannot read the design"),
        "{log}"
    );
    // NULL resource location.
    let log = Inst::with(&fx.guid, None, "null").err().expect("NULL");
    assert!(log.contains("fmuResourceLocation is NULL"), "{log}");
    // A malformed design (with the GUID that matches its bytes, so the parser is reached).
    let bad = temp_dir("bad-design");
    let text = "kind = \"fsmc\"\n[plant\nA = 1\n";
    std::fs::write(bad.join("design.toml"), text).unwrap();
    // No GUID can match: the file does not parse.
    let guid = "{00000000-0000-0000-0000-000000000000}";
    let log = Inst::with(guid, Some(&file_uri(&bad)), "bad")
        .err()
        .expect("NULL");
    assert!(
        log.contains("fmi2Instantiate") && log.contains("design.toml"),
        "{log}"
    );
    // A design that is well-formed TOML but fails validation (CB = 0).
    let design = DesignFile::load(&root().join("fmu/FSMC.toml")).unwrap();
    let text = design.to_toml().replace("C = [1.0, 1.0]", "C = [0.0, 1.0]");
    assert!(text.contains("C = [0.0, 1.0]"), "{text}");
    let dir = temp_dir("invalid-design");
    std::fs::write(dir.join("design.toml"), &text).unwrap();
    // The design fails its checks before any GUID is compared.
    let log = Inst::with(
        "{00000000-0000-0000-0000-000000000000}",
        Some(&file_uri(&dir)),
        "invalid",
    )
    .err()
    .expect("NULL");
    assert!(
        log.contains("fmi2Instantiate") && log.contains("C*B"),
        "{log}"
    );
    // GUID mismatch.
    let log = Inst::with(
        "{00000000-0000-0000-0000-000000000000}",
        Some(&fx.uri),
        "guid",
    )
    .err()
    .expect("NULL");
    assert!(log.contains("GUID mismatch"), "{log}");
    // Resource URIs hosts pass: four slashes, trailing slash, percent-encoding, file:/.
    let p = fx.resources.display().to_string();
    for uri in [
        format!("file:///{}", p.trim_start_matches('/')),
        format!("file:////{}", p.trim_start_matches('/')),
        format!("file://{p}/"),
        format!("file:{p}"),
        format!("file://localhost{p}"),
        format!("file://{}", p.replace('-', "%2D")),
    ] {
        let c = CString::new(uri.clone()).unwrap();
        assert!(Inst::with(&fx.guid, Some(&c), "uri").is_ok(), "{uri}");
    }
    // Not a file URI.
    let c = CString::new("http://example.invalid/resources").unwrap();
    assert!(Inst::with(&fx.guid, Some(&c), "uri").is_err());
}

#[test]
fn instantiate_with_bad_arguments_returns_null() {
    let fx = Fixture::new("FSMC");
    let cb = callbacks(std::ptr::null_mut());
    let name = CString::new("x").unwrap();
    let guid = CString::new(fx.guid.clone()).unwrap();
    // SAFETY: the FMU must check every pointer.
    unsafe {
        // Model Exchange is not offered.
        assert!(
            fmi2Instantiate(name.as_ptr(), 0, guid.as_ptr(), fx.uri.as_ptr(), &cb, 0, 0).is_null()
        );
        // NULL callbacks, NULL name, NULL GUID.
        assert!(
            fmi2Instantiate(
                name.as_ptr(),
                1,
                guid.as_ptr(),
                fx.uri.as_ptr(),
                std::ptr::null(),
                0,
                0
            )
            .is_null()
        );
        assert!(
            fmi2Instantiate(
                std::ptr::null(),
                1,
                guid.as_ptr(),
                fx.uri.as_ptr(),
                &cb,
                0,
                0
            )
            .is_null()
        );
        assert!(
            fmi2Instantiate(
                name.as_ptr(),
                1,
                std::ptr::null(),
                fx.uri.as_ptr(),
                &cb,
                0,
                0
            )
            .is_null()
        );
        // fmusim passes no allocate/free (they are never used) and env NULL: works.
        let c = fmi2Instantiate(name.as_ptr(), 1, guid.as_ptr(), fx.uri.as_ptr(), &cb, 0, 1);
        assert!(!c.is_null());
        fmi2FreeInstance(c);
    }
}
