//! FMU state snapshots (`fmi2GetFMUstate`/`fmi2SetFMUstate`) and their serialized form.
//!
//! A [`Snapshot`] holds everything that makes an instance what it is at one moment: the FMI
//! state, the times, the lazy-evaluation flags, the whole value store and the model's internal
//! state (`Model::save_state`). It is plain data: no pointers, so it can be copied into bytes.
//!
//! The serialized form is little-endian and versioned:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `FSMCFMUS` |
//! | 4 | format version (u32, currently 2) |
//! | 8 | fingerprint of the FMU (FNV-1a 64 of its GUID): a buffer of another FMU is refused |
//! | 2 | FMI state (u16, one bit of [`State`]) |
//! | 1 | flags: bit 0 `config_stale`, bit 1 `outputs_stale`, bit 2 a stop time is set |
//! | 4 × 8 | start time, time, last successful time, stop time (f64; 0 when none is set) |
//! | 4 + 8·n | value store: count (u32), then the values (f64) |
//! | 4 + 8·m | model state: count (u32), then the numbers (f64) |
//! | 8 | checksum: FNV-1a 64 of every byte before it |
//!
//! Every length is checked before it is read; a truncated, corrupted or foreign buffer is an
//! error with a reason, never a panic.

use super::instance::State;

pub const MAGIC: &[u8; 8] = b"FSMCFMUS";
/// 2: the stop time of `fmi2SetupExperiment`, and the FSMC's sample clock in its model state.
pub(crate) const FORMAT_VERSION: u32 = 2;

/// Everything needed to put an instance back where it was.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    pub state: State,
    pub start_time: f64,
    pub time: f64,
    /// The stop time of `fmi2SetupExperiment`, if one was given.
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
    pub config_stale: bool,
    pub outputs_stale: bool,
    pub values: Vec<f64>,
    /// `Model::save_state`, empty when the model was not configured (`config_stale`).
    pub model_state: Vec<f64>,
}

/// FNV-1a, 64 bit: the checksum and the GUID fingerprint (no dependency, stable forever).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        hash ^= b as u64;
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    hash
}

/// The states in which an instance of this FMU can call `fmi2GetFMUstate`: the standard
/// allows it in every state but StepInProgress and Fatal, and these FMUs never enter
/// StepFailed or StepCanceled (every step completes or fails with fmi2Error). A snapshot in
/// any other state was not made by an instance.
pub(crate) const RESTORABLE: [State; 5] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
    State::Terminated,
    State::Error,
];

/// Header: magic, version, fingerprint, state, flags, four times.
const FIXED: usize = 8 + 4 + 8 + 2 + 1 + 4 * 8;

impl Snapshot {
    /// The size of [`Snapshot::serialize`]'s output.
    pub fn serialized_size(&self) -> usize {
        FIXED + 4 + 8 * self.values.len() + 4 + 8 * self.model_state.len() + 8
    }

    /// Writes the serialized form into `out`, which must be exactly
    /// [`Snapshot::serialized_size`] bytes or longer (the rest is left untouched).
    pub fn serialize_into(&self, fingerprint: u64, out: &mut [u8]) -> Result<(), String> {
        let size = self.serialized_size();
        if out.len() < size {
            return Err(format!(
                "the buffer has {} bytes, the serialized FMU state needs {size} (see fmi2SerializedFMUstateSize)",
                out.len()
            ));
        }
        if self.values.len() > u32::MAX as usize || self.model_state.len() > u32::MAX as usize {
            return Err("the FMU state is too large to serialize".into());
        }
        let mut w = Writer { out, pos: 0 };
        w.put(MAGIC);
        w.put(&FORMAT_VERSION.to_le_bytes());
        w.put(&fingerprint.to_le_bytes());
        w.put(&(self.state as u16).to_le_bytes());
        w.put(&[self.config_stale as u8
            | (self.outputs_stale as u8) << 1
            | (self.stop_time.is_some() as u8) << 2]);
        let stop = self.stop_time.unwrap_or(0.0);
        for t in [self.start_time, self.time, self.last_successful_time, stop] {
            w.put(&t.to_le_bytes());
        }
        for list in [&self.values, &self.model_state] {
            w.put(&(list.len() as u32).to_le_bytes());
            for v in list.iter() {
                w.put(&v.to_le_bytes());
            }
        }
        let checksum = fnv1a(&w.out[..w.pos]);
        w.put(&checksum.to_le_bytes());
        debug_assert_eq!(w.pos, size);
        Ok(())
    }

    pub fn serialize(&self, fingerprint: u64) -> Vec<u8> {
        let mut out = vec![0; self.serialized_size()];
        self.serialize_into(fingerprint, &mut out)
            .expect("buffer of the right size");
        out
    }

    /// Reads a buffer written by [`Snapshot::serialize`] for the FMU with `fingerprint` and
    /// `n_values` variables.
    pub fn deserialize(
        bytes: &[u8],
        fingerprint: u64,
        n_values: usize,
    ) -> Result<Snapshot, String> {
        let mut r = Reader { bytes, pos: 0 };
        let magic = r.take(8, "magic")?;
        if magic != MAGIC {
            return Err("not a serialized FMU state of this FMU (wrong magic)".into());
        }
        let version = r.u32("format version")?;
        if version != FORMAT_VERSION {
            return Err(format!(
                "serialized FMU state has format version {version}, this FMU reads version {FORMAT_VERSION}"
            ));
        }
        if r.u64("fingerprint")? != fingerprint {
            return Err(
                "the serialized FMU state belongs to another FMU (its GUID fingerprint differs)"
                    .into(),
            );
        }
        // The checksum next: everything after this point is known to be what was written.
        if bytes.len() < r.pos + 8 {
            return Err(format!(
                "serialized FMU state is truncated ({} bytes)",
                bytes.len()
            ));
        }
        let body_end = bytes.len() - 8;
        let stored = u64::from_le_bytes(bytes[body_end..].try_into().expect("8 bytes"));
        if fnv1a(&bytes[..body_end]) != stored {
            return Err(
                "serialized FMU state is corrupted (checksum mismatch) or truncated".into(),
            );
        }
        let mut r = Reader {
            bytes: &bytes[..body_end],
            pos: r.pos,
        };
        let bits = u16::from_le_bytes(r.take(2, "state")?.try_into().expect("2 bytes"));
        let state = RESTORABLE
            .into_iter()
            .find(|s| *s as u16 == bits)
            .ok_or_else(|| {
                format!(
                    "serialized FMU state has the FMI state {bits:#x}, which is not one an instance of this FMU can save ({})",
                    RESTORABLE.map(State::name).join(", ")
                )
            })?;
        let flags = r.take(1, "flags")?[0];
        if flags & !0b111 != 0 {
            return Err(format!(
                "serialized FMU state has invalid flags ({flags:#x})"
            ));
        }
        let start_time = r.f64("start time")?;
        let time = r.f64("time")?;
        let last_successful_time = r.f64("last successful time")?;
        let stop = r.f64("stop time")?;
        let values = r.f64s("value store")?;
        if values.len() != n_values {
            return Err(format!(
                "serialized FMU state has {} values, this FMU has {n_values} variables",
                values.len()
            ));
        }
        let model_state = r.f64s("model state")?;
        if r.pos != r.bytes.len() {
            return Err(format!(
                "serialized FMU state has {} unexpected trailing bytes",
                r.bytes.len() - r.pos
            ));
        }
        // The model state is the model's business (it may hold NaN as "not yet known");
        // times and variable values are always finite in a live instance.
        let all_finite = [start_time, time, last_successful_time, stop]
            .iter()
            .chain(&values)
            .all(|v| v.is_finite());
        if !all_finite {
            return Err("serialized FMU state contains a time or value that is not finite".into());
        }
        let stop_time = (flags & 4 != 0).then_some(stop);
        if stop_time.is_some_and(|stop| stop < start_time) || (stop_time.is_none() && stop != 0.0) {
            return Err(format!(
                "serialized FMU state has an inconsistent stop time {stop:e} (start time {start_time:e})"
            ));
        }
        let snapshot = Snapshot {
            state,
            start_time,
            time,
            stop_time,
            last_successful_time,
            config_stale: flags & 1 != 0,
            outputs_stale: flags & 2 != 0,
            values,
            model_state,
        };
        snapshot.check()?;
        Ok(snapshot)
    }

    /// What holds for every snapshot of a live instance (the checksum only catches accidents,
    /// so each is checked): a state it can save in ([`RESTORABLE`]), finite times with the
    /// last successful time equal to the time (every completed step sets both), no step
    /// before initialization (time = start time in Instantiated and Initialization Mode) or
    /// back in time, an unconfigured model in Instantiated, and no model state without a
    /// configured model.
    pub fn check(&self) -> Result<(), String> {
        let forged = |what: &str| {
            Err(format!(
                "the FMU state is not one an instance can be in: {what}"
            ))
        };
        if !RESTORABLE.contains(&self.state) {
            return forged(&format!("state {}", self.state.name()));
        }
        let times = [self.start_time, self.time, self.last_successful_time];
        if !times.iter().all(|t| t.is_finite()) {
            return forged("a time is not finite");
        }
        if self.last_successful_time != self.time {
            return forged(&format!(
                "last successful time {:e} differs from the time {:e}",
                self.last_successful_time, self.time
            ));
        }
        let before_steps = matches!(self.state, State::Instantiated | State::InitializationMode);
        if (before_steps && self.time != self.start_time) || self.time < self.start_time {
            return forged(&format!(
                "time {:e} in state {} with start time {:e}",
                self.time,
                self.state.name(),
                self.start_time
            ));
        }
        if self.state == State::Instantiated && !self.config_stale {
            return forged("a configured model in state Instantiated");
        }
        if self.config_stale && !self.model_state.is_empty() {
            return forged("a model state without a configured model");
        }
        Ok(())
    }
}

struct Writer<'a> {
    out: &'a mut [u8],
    pos: usize,
}

impl Writer<'_> {
    fn put(&mut self, bytes: &[u8]) {
        self.out[self.pos..self.pos + bytes.len()].copy_from_slice(bytes);
        self.pos += bytes.len();
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&end| end <= self.bytes.len())
            .ok_or_else(|| {
                format!(
                    "serialized FMU state is truncated: {what} needs {n} bytes at offset {}, {} left",
                    self.pos,
                    self.bytes.len().saturating_sub(self.pos)
                )
            })?;
        let slice = &self.bytes[self.pos..end];
        self.pos = end;
        Ok(slice)
    }
    fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4, what)?.try_into().expect("4 bytes"),
        ))
    }
    fn u64(&mut self, what: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8, what)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_le_bytes(
            self.take(8, what)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64s(&mut self, what: &str) -> Result<Vec<f64>, String> {
        let n = self.u32(what)? as usize;
        // Check the whole length before allocating: a corrupted count cannot ask for gigabytes.
        let bytes = self.take(n.checked_mul(8).ok_or("length overflow")?, what)?;
        Ok(bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Snapshot {
        Snapshot {
            state: State::StepComplete,
            start_time: 0.0,
            time: 1.25,
            stop_time: Some(10.0),
            last_successful_time: 1.25,
            config_stale: false,
            outputs_stale: true,
            values: vec![1.0, -2.5, 3.0e-300],
            model_state: vec![0.5, 7.0],
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let s = sample();
        let bytes = s.serialize(42);
        assert_eq!(bytes.len(), s.serialized_size());
        assert_eq!(Snapshot::deserialize(&bytes, 42, 3).unwrap(), s);
    }

    #[test]
    fn every_truncation_and_every_flipped_byte_is_refused() {
        let bytes = sample().serialize(42);
        for n in 0..bytes.len() {
            assert!(
                Snapshot::deserialize(&bytes[..n], 42, 3).is_err(),
                "prefix {n}"
            );
        }
        for i in 0..bytes.len() {
            for bit in 0..8 {
                let mut b = bytes.clone();
                b[i] ^= 1 << bit;
                assert!(
                    Snapshot::deserialize(&b, 42, 3).is_err(),
                    "byte {i} bit {bit}"
                );
            }
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(Snapshot::deserialize(&longer, 42, 3).is_err());
    }

    #[test]
    fn foreign_and_mismatched_buffers_are_refused() {
        let bytes = sample().serialize(42);
        let e = Snapshot::deserialize(&bytes, 43, 3).unwrap_err();
        assert!(e.contains("another FMU"), "{e}");
        let e = Snapshot::deserialize(&bytes, 42, 4).unwrap_err();
        assert!(e.contains("3 values"), "{e}");
        let e = Snapshot::deserialize(b"garbage garbage garbage", 42, 3).unwrap_err();
        assert!(e.contains("magic"), "{e}");
    }

    #[test]
    fn fnv1a_matches_the_published_test_vectors() {
        // From the FNV reference (Fowler/Noll/Vo): FNV-1a 64 of "" and "a".
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
