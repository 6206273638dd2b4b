//! `BoxDdp::solve` performs no heap allocation once the solver is built (a counting global
//! allocator; this file is its own test binary so no other test allocates concurrently).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use redres_model::control::SolveControl;
use redres_model::ddp::{BoxDdp, CarriageProblem};
use redres_model::plan::SolverStatus;
use redres_model::settings::DdpOptions;

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::SeqCst) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::SeqCst) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count<T>(f: impl FnOnce() -> T) -> (T, usize) {
    ALLOCATIONS.store(0, Ordering::SeqCst);
    COUNTING.store(true, Ordering::SeqCst);
    let v = f();
    COUNTING.store(false, Ordering::SeqCst);
    (v, ALLOCATIONS.load(Ordering::SeqCst))
}

#[test]
fn solve_allocates_nothing_after_new() {
    // The counter works at all (so a zero below means something).
    let (v, n) = count(|| vec![1u8; 10]);
    assert_eq!((v.len(), n), (10, 1));

    let n1 = 2601;
    let reference: Vec<f64> = (0..n1)
        .map(|k| {
            let s = k as f64 / (n1 - 1) as f64;
            0.05 + 0.35 * (std::f64::consts::PI * s).sin().powi(2) * (1.0 - 2.0 * s)
        })
        .collect();
    let mut out = vec![0.0; n1];
    let ctl = SolveControl::with_deadline(
        std::time::Instant::now() + std::time::Duration::from_secs(3600),
    );
    let opts = DdpOptions::default();
    let mut ddp = BoxDdp::new(n1);
    for (len, c_a) in [(n1, 0.003), (261, 0.003), (n1, 0.0), (2, 0.003)] {
        let p = CarriageProblem {
            reference: &reference[..len],
            dt: 1.3 / (len - 1) as f64,
            c_r: 1.0,
            c_a,
            lower: -0.25,
            upper: 0.25,
        };
        let (report, allocations) = count(|| ddp.solve(&p, &opts, &ctl, &mut out[..len]));
        let report = report.expect("valid problem");
        assert_eq!(report.status, SolverStatus::Converged);
        assert!(report.iterations >= 1);
        assert_eq!(
            allocations, 0,
            "solve allocated {allocations} times (len {len}, c_a {c_a})"
        );
    }
}
