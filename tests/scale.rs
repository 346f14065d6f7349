//! A long chain loads in memory linear in its length: a 20,000-link chain built from URDF
//! peaks near 260 MB, most of it urdf-rs's document tree (support chains stored for every
//! joint added 1.6 GB), and loads in seconds. A counting allocator measures the peak of
//! live bytes.
#![allow(unsafe_code)] // a counting global allocator is unsafe by nature

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use opspace::*;

struct Peak;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Peak {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let now = LIVE.fetch_add(l.size(), Ordering::Relaxed) + l.size();
        PEAK.fetch_max(now, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        let now = LIVE.fetch_add(n, Ordering::Relaxed) + n;
        PEAK.fetch_max(now, Ordering::Relaxed);
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Peak = Peak;

fn chain(n: usize) -> String {
    let mut t = String::from("<robot name=\"chain\"><link name=\"l0\"/>\n");
    for i in 1..=n {
        t.push_str(&format!(
            "<link name=\"l{i}\"><inertial><origin xyz=\"0.05 0 0\"/><mass value=\"0.1\"/><inertia ixx=\"1e-4\" ixy=\"0\" ixz=\"0\" iyy=\"1e-4\" iyz=\"0\" izz=\"1e-4\"/></inertial></link>\n\
             <joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/><origin xyz=\"0.1 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n",
            i - 1
        ));
    }
    t.push_str("</robot>");
    t
}

#[test]
fn a_20000_link_chain_loads_in_linear_memory() {
    let n = 20_000;
    let text = chain(n);
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let t0 = std::time::Instant::now();
    let model = Model::from_urdf_str(&text).unwrap();
    let took = t0.elapsed();
    let peak = PEAK.load(Ordering::Relaxed) - base;
    println!(
        "{n}-link chain: loaded in {took:?}, peak {:.0} MB above the text's {:.0} MB",
        peak as f64 / 1e6,
        text.len() as f64 / 1e6
    );
    assert_eq!(model.dof(), n);
    assert_eq!(model.depth(n - 1), n - 1);
    // urdf-rs's document tree takes most of it (about 260 MB); the quadratic support
    // chains alone were 1.6 GB.
    assert!(peak < 600_000_000, "peak {peak} bytes");
    assert!(took.as_secs_f64() < 20.0, "{took:?}");
}
