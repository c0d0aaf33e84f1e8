//! The core's clock as the benchmarks see it (`cargo bench -p rprkin-kin
//! --bench clock`): a chain of dependent 64-bit integer multiplies (a
//! number squared again and again), each waiting for the one before. A
//! multiply's latency is three cycles on the x86-64 cores of the last
//! decade (AMD Zen, Intel since Sandy Bridge), so three cycles over the time
//! of one multiply is the clock there; elsewhere the figure compares runs
//! on one machine. Shared machines boost and throttle: `./bench.sh` prints
//! it before and after its timings, so that figures taken at different
//! clocks are not compared as if the difference were the code's.

use std::hint::black_box;
use std::time::Instant;

/// Multiplies a round, in four-deep groups so that the loop's own counter
/// is off the chain.
const CHAIN: u64 = 50_000_000;

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        // Squaring: the compiler cannot fold a chain of squares, and an
        // odd number stays odd (never 0).
        let mut x = black_box(3u64);
        let t = Instant::now();
        for _ in 0..CHAIN / 4 {
            x = x.wrapping_mul(x);
            x = x.wrapping_mul(x);
            x = x.wrapping_mul(x);
            x = x.wrapping_mul(x);
        }
        black_box(x);
        best = best.min(t.elapsed().as_secs_f64());
    }
    let per_multiply = best / CHAIN as f64;
    println!(
        "clock: {:.2} GHz (a dependent 64-bit multiply every {:.3} ns, taken as 3 cycles; least of five rounds of {} million)",
        3.0 / per_multiply / 1e9,
        per_multiply * 1e9,
        CHAIN / 1_000_000
    );
}
