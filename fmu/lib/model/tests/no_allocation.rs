//! The step path allocates nothing: a counting global allocator sees zero allocations
//! while the model is evaluated and integrated (RK4 and Dormand-Prince) on every terrain.
//! It counts this thread's allocations only: the test harness's other threads may
//! allocate at any time (seen once in CI: 4 allocations that were not ours).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use twr_model::dopri5::{Dopri5, Tolerance};
use twr_model::rk4::rk4_step;
use twr_model::terrain::{Bump, Flat, Incline, Table, Wavy};
use twr_model::{Params, Robot, STATE_DIM, State, TerrainKind};

struct Counting;

thread_local! {
    // A const-initialized Cell: reading it allocates nothing.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // try_with: during thread teardown the slot may be gone; those are not ours.
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_does_not_allocate() {
    let params = Params::chapter_4();
    let table = Table::new(&[(0.0, 0.0), (1.0, 0.05), (2.0, -0.02), (3.0, 0.0)], 0.3).unwrap();
    let terrains = [
        TerrainKind::Flat(Flat),
        TerrainKind::Incline(Incline::new(0.1).unwrap()),
        TerrainKind::Bump(Bump::thesis()),
        TerrainKind::Wavy(Wavy::new(0.05, 2.0).unwrap()),
        TerrainKind::Table(table),
    ];
    let robots: Vec<_> = terrains
        .into_iter()
        .map(|t| Robot::new(params, t).unwrap())
        .collect();
    let mut solver = Dopri5::new(Tolerance::default()).unwrap();
    let start = State {
        x: 0.5,
        x_dot: 1.0,
        ..State::default()
    };

    let before = allocations();
    let mut sink = 0.0;
    for robot in &robots {
        let mut f = |_t: f64, y: &[f64; STATE_DIM]| robot.derivative(y, 0.5);
        let mut y = start.to_array();
        for k in 0..200 {
            let t = k as f64 * 1e-3;
            y = solver.integrate(&mut f, t, &y, t + 1e-3).unwrap();
            y = rk4_step(&mut f, t, &y, 1e-4);
        }
        let s = State::from_array(&y);
        sink += robot.energy(&s).total() + robot.contact_forces(&s, 0.5).normal;
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(after - before, 0, "the step path allocated");
}
