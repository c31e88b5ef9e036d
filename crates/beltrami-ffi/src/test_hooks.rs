//! Hooks for the tests of the C ABI's panic boundary.

use crate::{beltrami_status, boundary};

/// Test hook: panics inside a parallel loop of the core and returns `BELTRAMI_PANIC`, proving the
/// boundary holds. Built only with the `test-hooks` feature, so it is not in the shipped library.
#[no_mangle]
pub extern "C" fn beltrami_debug_panic() -> beltrami_status {
    use rayon::prelude::*;
    boundary(|| {
        (0..64usize).into_par_iter().for_each(|i| {
            if i == 37 {
                panic!("debug panic at element {i}");
            }
        });
        Ok(())
    })
}
