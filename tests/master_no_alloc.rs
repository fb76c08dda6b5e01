//! No heap allocation per communication step in the master: the paper's closed loop in
//! `run_jacobi` over 1 s and over 10 s at 1 ms (1 000 and 10 000 steps) makes the same number
//! of allocations, so none of them is per step (the trajectory is one flat buffer reserved
//! before the loop). A counting global allocator counts the allocations on this test's
//! thread; the FMUs are dlopen'ed copies of `libfsmc.so` with their own allocator, so only
//! the master's allocations are counted (the FMUs' side is `tests/no_alloc.rs`).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use fsmc::master::{Fmu, Options, Participant, connect_by_name, run_jacobi};
use fsmc::models::DesignFile;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    // `try_with`: the allocator can run while thread-locals are being torn down.
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        }
    });
}

// SAFETY: forwards every call to the system allocator; the bookkeeping touches only
// const-initialised thread-locals without destructors, which never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: forwarded contract.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: forwarded contract.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: forwarded contract.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded contract.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made on this thread while `body` runs.
fn allocations(body: impl FnOnce()) -> u64 {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|on| on.set(true));
    body();
    COUNTING.with(|on| on.set(false));
    COUNT.with(|c| c.get())
}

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

#[test]
fn the_master_does_not_allocate_per_step() {
    let dir = std::env::temp_dir().join(format!("fsmc-master-no-alloc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The counter works: a Vec allocates.
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))), 1);
    let fsmc = exported("FSMC", &dir);
    let plant = exported("Plant", &dir);
    let participants = [
        Participant {
            name: "FSMC".into(),
            fmu: &fsmc,
            parameters: Vec::new(),
        },
        Participant {
            name: "Plant".into(),
            fmu: &plant,
            parameters: Vec::new(),
        },
    ];
    let connections = connect_by_name(&participants);
    let run = |stop: f64| {
        let mut rows = 0;
        let count = allocations(|| {
            let trajectory = run_jacobi(&participants, &connections, Options::new(0.0, stop, 1e-3))
                .expect("closed loop");
            rows = trajectory.len();
            drop(trajectory);
        });
        (count, rows)
    };
    // A first run for whatever is allocated once per process (e.g. lazily initialised
    // statics), then the two that are compared.
    let _ = run(0.01);
    let (short, short_rows) = run(1.0);
    let (long, long_rows) = run(10.0);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!((short_rows, long_rows), (1_001, 10_001));
    assert!(short > 0, "a run allocates its setup and its trajectory");
    assert_eq!(
        long, short,
        "allocations of a run of 10 000 steps ({long}) and of 1 000 steps ({short}): the difference is per-step allocation"
    );
}
