//! FMU state: save at t = 1 s, run to 2 s, restore, run again: bit-identical outputs; the same
//! through fmi2SerializeFMUstate / fmi2DeSerializeFMUstate (into the same instance and into a
//! fresh one). Truncated, corrupted and foreign buffers, and foreign or freed FMU-state
//! pointers, give fmi2Error.

mod common;

use common::fmu::*;
use common::*;
use std::ffi::c_char;

const H: f64 = 1e-3;

fn get_state(inst: &Inst) -> Fmi2FmuState {
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    // SAFETY: live instance, valid out-pointer.
    assert_eq!(
        unsafe { fmi2GetFMUstate(inst.c, &mut s) },
        OK,
        "{}",
        inst.log_text()
    );
    assert!(!s.is_null());
    s
}

fn set_state(inst: &Inst, s: Fmi2FmuState) -> u32 {
    // SAFETY: live instance; the pointer is validated by the FMU.
    unsafe { fmi2SetFMUstate(inst.c, s) }
}

fn free_state(inst: &Inst, s: &mut Fmi2FmuState) {
    // SAFETY: live instance, its own FMU state.
    assert_eq!(unsafe { fmi2FreeFMUstate(inst.c, s) }, OK);
    assert!(s.is_null());
}

fn serialize(inst: &Inst, s: Fmi2FmuState) -> Vec<u8> {
    let mut size = 0usize;
    // SAFETY: live instance, its own FMU state, buffers of the stated sizes.
    unsafe {
        assert_eq!(fmi2SerializedFMUstateSize(inst.c, s, &mut size), OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(
            fmi2SerializeFMUstate(inst.c, s, bytes.as_mut_ptr() as *mut c_char, size),
            OK
        );
        bytes
    }
}

fn deserialize(inst: &Inst, bytes: &[u8]) -> Result<Fmi2FmuState, String> {
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    // SAFETY: live instance, buffer of the stated size, valid out-pointer.
    let status = unsafe {
        fmi2DeSerializeFMUstate(inst.c, bytes.as_ptr() as *const c_char, bytes.len(), &mut s)
    };
    if status == OK {
        Ok(s)
    } else {
        assert_eq!(status, ERROR);
        assert!(s.is_null());
        Err(inst.last_log())
    }
}

#[test]
fn save_run_restore_run_is_bit_identical() {
    let fsmc = Fixture::new("FSMC");
    let plant = Fixture::new("Plant");
    let mut lp = Loop::new(&fsmc, &plant);
    lp.run(0, 1000, H);
    let mut sc = get_state(&lp.ctrl);
    let mut sp = get_state(&lp.plant);
    let first = lp.run(1000, 2000, H);
    assert_eq!(set_state(&lp.ctrl, sc), OK, "{}", lp.ctrl.log_text());
    assert_eq!(set_state(&lp.plant, sp), OK, "{}", lp.plant.log_text());
    let second = lp.run(1000, 2000, H);
    assert_bit_identical(&first, &second, "restored FMU state");
    // The run really moved: the state at 2 s differs from the one at 1 s.
    assert_ne!(first[0][1..], first[999][1..]);

    // Through the serialized form, into the same instances.
    let bc = serialize(&lp.ctrl, sc);
    let bp = serialize(&lp.plant, sp);
    free_state(&lp.ctrl, &mut sc);
    free_state(&lp.plant, &mut sp);
    let mut dc = deserialize(&lp.ctrl, &bc).unwrap();
    let mut dp = deserialize(&lp.plant, &bp).unwrap();
    assert_eq!(set_state(&lp.ctrl, dc), OK);
    assert_eq!(set_state(&lp.plant, dp), OK);
    let third = lp.run(1000, 2000, H);
    assert_bit_identical(&first, &third, "deserialized FMU state");
    free_state(&lp.ctrl, &mut dc);
    free_state(&lp.plant, &mut dp);

    // Into fresh instances (as a host that saved the bytes to disk would).
    let ctrl = fsmc.instantiate("FSMC2");
    let p = plant.instantiate("Plant2");
    let mut dc = deserialize(&ctrl, &bc).unwrap();
    let mut dp = deserialize(&p, &bp).unwrap();
    assert_eq!(set_state(&ctrl, dc), OK, "{}", ctrl.log_text());
    assert_eq!(set_state(&p, dp), OK, "{}", p.log_text());
    free_state(&ctrl, &mut dc);
    free_state(&p, &mut dp);
    let mut fresh = Loop::from_instances(&fsmc, &plant, ctrl, p);
    let fourth = fresh.run(1000, 2000, H);
    assert_bit_identical(&first, &fourth, "deserialized into a fresh instance");
}

#[test]
fn restore_after_error_continues_the_run() {
    let fsmc = Fixture::new("FSMC");
    let plant = Fixture::new("Plant");
    let mut lp = Loop::new(&fsmc, &plant);
    lp.run(0, 300, H);
    let sc = get_state(&lp.ctrl);
    let sp = get_state(&lp.plant);
    let expected = lp.run(300, 400, H);
    // An error (wrong time), then the host restores the last good state (FMI 2.0 2.1.3).
    assert_eq!(lp.ctrl.step(9.0, H), ERROR);
    assert_eq!(lp.ctrl.probe_state(), "Error");
    assert_eq!(set_state(&lp.ctrl, sc), OK, "{}", lp.ctrl.log_text());
    assert_eq!(set_state(&lp.plant, sp), OK);
    let got = lp.run(300, 400, H);
    assert_bit_identical(&expected, &got, "restored after an error");
}

#[test]
fn overwriting_an_existing_state() {
    let fx = Fixture::new("Plant");
    let mut inst = fx.instantiate("p");
    inst.init(0.0);
    let mut s = get_state(&inst);
    let before = s;
    for k in 0..10 {
        assert_eq!(inst.step(k as f64 * H, H), OK);
    }
    let x = inst.get_vec(&fx.outputs);
    // *FMUstate != NULL: the existing state is overwritten, the pointer stays.
    // SAFETY: live instance, its own FMU state.
    assert_eq!(unsafe { fmi2GetFMUstate(inst.c, &mut s) }, OK);
    assert_eq!(s, before);
    assert_eq!(inst.step(10.0 * H, H), OK);
    assert_eq!(set_state(&inst, s), OK);
    assert_eq!(inst.get_vec(&fx.outputs), x);
    free_state(&inst, &mut s);
}

#[test]
fn bad_buffers_and_pointers_are_refused() {
    let fsmc = Fixture::new("FSMC");
    let plant = Fixture::new("Plant");
    let mut c = fsmc.instantiate("c");
    let mut p = plant.instantiate("p");
    c.init(0.0);
    p.init(0.0);
    let mut sc = get_state(&c);
    let mut sp = get_state(&p);
    let bytes = serialize(&c, sc);

    // Truncated at every length.
    for n in [0, 1, 7, 8, 12, 20, bytes.len() / 2, bytes.len() - 1] {
        let e = deserialize(&c, &bytes[..n]).unwrap_err();
        assert!(e.contains("fmi2DeSerializeFMUstate"), "{e}");
        assert_eq!(c.reset(), OK);
    }
    // Corrupted: every byte flipped in turn.
    for i in 0..bytes.len() {
        let mut b = bytes.clone();
        b[i] ^= 0x5a;
        assert!(deserialize(&c, &b).is_err(), "byte {i}");
        assert_eq!(c.reset(), OK);
    }
    // Foreign: the plant's buffer into the controller (another GUID).
    let foreign = serialize(&p, sp);
    let e = deserialize(&c, &foreign).unwrap_err();
    assert!(e.contains("another FMU"), "{e}");
    assert_eq!(c.reset(), OK);
    // Not an FMU state at all.
    let e = deserialize(&c, b"this is not an FMU state, just text....").unwrap_err();
    assert!(e.contains("magic"), "{e}");
    assert_eq!(c.reset(), OK);

    // The plant's FMU-state pointer handed to the controller: refused without being read.
    assert_eq!(set_state(&c, sp), ERROR);
    assert!(
        c.last_log().contains("was not created by this instance"),
        "{}",
        c.last_log()
    );
    assert_eq!(c.reset(), OK);
    // A garbage pointer.
    let mut junk = [0u64; 8];
    assert_eq!(set_state(&c, junk.as_mut_ptr() as Fmi2FmuState), ERROR);
    assert_eq!(c.reset(), OK);
    // A freed one (double free is refused too).
    let stale = sc;
    free_state(&c, &mut sc);
    assert_eq!(set_state(&c, stale), ERROR);
    let mut again = stale;
    // SAFETY: the FMU validates the pointer against its own list.
    assert_eq!(unsafe { fmi2FreeFMUstate(c.c, &mut again) }, ERROR);
    assert_eq!(c.reset(), OK);
    // Serialize into a buffer that is too small.
    let s = get_state(&c);
    let mut small = vec![0u8; 10];
    // SAFETY: buffer of the stated size.
    let status = unsafe { fmi2SerializeFMUstate(c.c, s, small.as_mut_ptr() as *mut c_char, 10) };
    assert_eq!(status, ERROR);
    assert!(c.last_log().contains("needs"), "{}", c.last_log());
    free_state(&p, &mut sp);
    // `s` is freed with the instance.
}
