//! Misuse of the FMU-state functions of every registered FMU through the raw C ABI:
//! truncated, corrupted, random and foreign serialized states, zero sizes, too-small
//! buffers, foreign and freed state pointers. Each is refused with fmi2Error and a message
//! naming the function and the reason, and the instance is unchanged and keeps running.

mod abi_support;

use abi_support::*;
use twr_fmi2::state_machine::MachineState;
use twr_fmi2::types::{Fmi2FmuState, Fmi2Status};

/// The outputs, bit for bit, as a fingerprint of the instance's state.
fn fingerprint(fmu: &Fmu, raw: &Raw) -> Vec<u64> {
    let mut out = Vec::new();
    for v in fmu.vars() {
        if v.kind.base_type() == twr_import::model_description::BaseType::Real {
            let (s, x) = raw.get_real(v.value_reference);
            assert_eq!(s, Fmi2Status::Ok, "{}", v.name);
            out.push(x.to_bits());
        }
    }
    let (s, t) = raw.real_status(KIND_LAST_SUCCESSFUL_TIME);
    assert_eq!(s, Fmi2Status::Ok);
    out.push(t.to_bits());
    out
}

/// A running instance a few steps in (the plant tilted, so its state moves).
fn running(fmu: &Fmu) -> Raw {
    let raw = fmu.instance("state");
    if fmu.is_plant() {
        assert_eq!(raw.set_real(fmu.vr("theta0"), 0.05), Fmi2Status::Ok);
    }
    raw.start();
    raw.set_real(fmu.real_input(), 0.1);
    for _ in 0..3 {
        assert_eq!(raw.step(1e-3), Fmi2Status::Ok);
    }
    raw.take_log();
    raw
}

#[test]
fn corrupted_truncated_and_random_state_bytes_are_refused() {
    for fmu in fmus() {
        let raw = running(&fmu);
        let good = raw.state_bytes();
        let before = fingerprint(&fmu, &raw);
        let f = "fmi2DeSerializeFMUstate";
        // Every truncation, including zero bytes.
        for n in 0..good.len() {
            let (s, p) = raw.deserialize(&good[..n]);
            assert!(p.is_null(), "no state handed out");
            raw.refused(s, f, &[]);
        }
        // One trailing byte too many.
        let mut longer = good.clone();
        longer.push(0);
        raw.refused(raw.deserialize(&longer).0, f, &["trailing"]);
        // Every byte flipped (magic, version, guid, lengths, payload, checksum).
        for i in 0..good.len() {
            let mut bad = good.clone();
            bad[i] ^= 0xff;
            let (s, p) = raw.deserialize(&bad);
            assert!(p.is_null());
            raw.refused(s, f, &[]);
        }
        // Single bit flips in the payload are caught by the checksum.
        let start = payload_start(&good);
        for i in (start..good.len() - 8).step_by(7) {
            let mut bad = good.clone();
            bad[i] ^= 1;
            raw.refused(raw.deserialize(&bad).0, f, &["checksum"]);
        }
        // Random bytes of the right length and of random lengths.
        let mut x = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for round in 0..200 {
            let n = if round % 2 == 0 {
                good.len()
            } else {
                (next() % 2000) as usize
            };
            let bad: Vec<u8> = (0..n).map(|_| next() as u8).collect();
            raw.refused(raw.deserialize(&bad).0, f, &[]);
        }
        // Zero size and NULL bytes with a size.
        let mut p: Fmi2FmuState = std::ptr::null_mut();
        let s = st(raw
            .call(|f, c| unsafe { (f.deserialize_fmu_state)(c, good.as_ptr().cast(), 0, &mut p) }));
        raw.refused(s, f, &[]);
        let s = st(raw.call(|f, c| unsafe {
            (f.deserialize_fmu_state)(c, std::ptr::null(), good.len(), &mut p)
        }));
        raw.refused(s, f, &["NULL"]);
        let s = st(raw.call(|f, c| unsafe {
            (f.deserialize_fmu_state)(c, good.as_ptr().cast(), good.len(), std::ptr::null_mut())
        }));
        raw.refused(s, f, &["NULL"]);
        // Nothing changed; the good bytes still restore and the run goes on.
        assert_eq!(fingerprint(&fmu, &raw), before, "{}", fmu.id());
        assert_eq!(
            raw.restore_bytes(&good),
            Fmi2Status::Ok,
            "{}",
            raw.log_text()
        );
        assert_eq!(fingerprint(&fmu, &raw), before);
        raw.ok(raw.step(1e-3), "doStep after refused states");
        eprintln!(
            "corrupted states: {} made {} checked calls ({} state bytes)",
            fmu.id(),
            raw.calls.get(),
            good.len()
        );
    }
}

#[test]
fn foreign_states_are_refused_and_another_instance_state_is_adopted() {
    let all = fmus();
    for (k, fmu) in all.iter().enumerate() {
        let raw = running(fmu);
        let before = fingerprint(fmu, &raw);
        // Another FMU's bytes.
        let other = &all[(k + 1) % all.len()];
        let foreign = running(other).state_bytes();
        raw.refused(
            raw.deserialize(&foreign).0,
            "fmi2DeSerializeFMUstate",
            &["another FMU"],
        );
        // Another FMU's bytes with our guid spliced in: still not ours (checksum or
        // payload layout).
        // Another instance's FMU state pointer.
        let twin = running(fmu);
        let (s, mut theirs) = twin.get_state();
        assert_eq!(s, Fmi2Status::Ok);
        raw.refused(
            raw.set_state(theirs),
            "fmi2SetFMUstate",
            &["not created by this instance"],
        );
        raw.refused(
            raw.free_state(&mut theirs),
            "fmi2FreeFMUstate",
            &["not created by this instance"],
        );
        let mut n = 0usize;
        raw.refused(
            st(raw.call(|f, c| unsafe { (f.serialized_fmu_state_size)(c, theirs, &mut n) })),
            "fmi2SerializedFMUstateSize",
            &["not created by this instance"],
        );
        raw.refused(raw.set_state(std::ptr::null_mut()), "fmi2SetFMUstate", &[]);
        assert_eq!(twin.free_state(&mut theirs), Fmi2Status::Ok);
        // A freed state pointer of our own.
        let (s, mut mine) = raw.get_state();
        assert_eq!(s, Fmi2Status::Ok);
        let stale = mine;
        assert_eq!(raw.free_state(&mut mine), Fmi2Status::Ok);
        assert!(mine.is_null(), "fmi2FreeFMUstate sets the pointer to NULL");
        assert_eq!(
            raw.free_state(&mut mine),
            Fmi2Status::Ok,
            "freeing NULL is a no-op"
        );
        raw.refused(raw.set_state(stale), "fmi2SetFMUstate", &["freed"]);
        assert_eq!(fingerprint(fmu, &raw), before);
        // Bytes of another instance of the same FMU (different inputs and parameters,
        // further in time) are a valid state: adopted whole.
        let twin = fmu.instance("twin");
        if fmu.is_plant() {
            assert_eq!(twin.set_real(fmu.vr("theta0"), -0.1), Fmi2Status::Ok);
        }
        twin.start();
        twin.set_real(fmu.real_input(), -0.3);
        for _ in 0..5 {
            assert_eq!(twin.step(1e-3), Fmi2Status::Ok);
        }
        let twin_print = fingerprint(fmu, &twin);
        let bytes = twin.state_bytes();
        assert_eq!(
            raw.restore_bytes(&bytes),
            Fmi2Status::Ok,
            "{}",
            raw.log_text()
        );
        assert_eq!(fingerprint(fmu, &raw), twin_print, "{}", fmu.id());
        raw.time.set(twin.time.get());
        assert_eq!(raw.step(1e-3), Fmi2Status::Ok);
        assert_eq!(twin.step(1e-3), Fmi2Status::Ok);
        assert_eq!(
            fingerprint(fmu, &raw),
            fingerprint(fmu, &twin),
            "same future"
        );
        eprintln!(
            "foreign states: {} made {} checked calls",
            fmu.id(),
            raw.calls.get()
        );
    }
}

#[test]
fn serializing_into_a_too_small_buffer_is_refused_and_writes_nothing() {
    for fmu in fmus() {
        let raw = running(&fmu);
        let (s, p) = raw.get_state();
        assert_eq!(s, Fmi2Status::Ok);
        let mut n = 0usize;
        assert_eq!(
            st(raw.call(|f, c| unsafe { (f.serialized_fmu_state_size)(c, p, &mut n) })),
            Fmi2Status::Ok
        );
        raw.refused(
            st(raw
                .call(|f, c| unsafe { (f.serialized_fmu_state_size)(c, p, std::ptr::null_mut()) })),
            "fmi2SerializedFMUstateSize",
            &["NULL"],
        );
        for size in [0, 1, n / 2, n - 1] {
            let mut buf = vec![0xa5u8; n];
            let s = st(raw.call(|f, c| unsafe {
                (f.serialize_fmu_state)(c, p, buf.as_mut_ptr().cast(), size)
            }));
            raw.refused(s, "fmi2SerializeFMUstate", &["size", &size.to_string()]);
            assert!(
                buf.iter().all(|&b| b == 0xa5),
                "{}: bytes written",
                fmu.id()
            );
        }
        let s =
            st(raw.call(|f, c| unsafe { (f.serialize_fmu_state)(c, p, std::ptr::null_mut(), n) }));
        raw.refused(s, "fmi2SerializeFMUstate", &["NULL"]);
        // A larger buffer is fine: exactly n bytes are written.
        let mut buf = vec![0xa5u8; n + 16];
        let s = st(raw.call(|f, c| unsafe {
            (f.serialize_fmu_state)(c, p, buf.as_mut_ptr().cast(), n + 16)
        }));
        raw.ok(s, "larger buffer");
        assert!(buf[n..].iter().all(|&b| b == 0xa5));
        assert_eq!(raw.restore_bytes(&buf[..n]), Fmi2Status::Ok);
        let mut p = p;
        assert_eq!(raw.free_state(&mut p), Fmi2Status::Ok);
        raw.ok(raw.step(1e-3), "doStep");
        eprintln!(
            "small buffers: {} made {} checked calls",
            fmu.id(),
            raw.calls.get()
        );
    }
}

/// Regression (found by this suite): a serialized state claiming calling-sequence state
/// Fatal (which fmi2GetFMUstate can never have saved) was restored, leaving an instance
/// that could only be freed. It is now refused as malformed.
#[test]
fn a_state_claiming_fatal_is_refused() {
    for fmu in fmus() {
        let raw = running(&fmu);
        let before = fingerprint(&fmu, &raw);
        assert_eq!(raw.forge_state(MachineState::Fatal), Fmi2Status::Error);
        let log = raw.take_log();
        assert!(
            log.iter()
                .any(|m| m.text.contains("fmi2DeSerializeFMUstate")),
            "{log:?}"
        );
        // A state byte beyond the enum too.
        let mut bytes = raw.state_bytes();
        let at = payload_start(&bytes);
        bytes[at] = 200;
        reseal(&mut bytes);
        raw.refused(raw.deserialize(&bytes).0, "fmi2DeSerializeFMUstate", &[]);
        assert_eq!(fingerprint(&fmu, &raw), before);
        raw.ok(raw.step(1e-3), "doStep");
    }
}
