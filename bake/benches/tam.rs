//! Benchmark of the TAM and paper stage: `cargo bench -p sketch-bake --bench tam`.
//! Prints the median and fastest of several runs at the default parameters
//! (8 tones with the full mip chain at the default 512² and at 1024²; paper 512²).

use sketch_bake::tam::{generate_paper, generate_tam, PaperParams, TamParams};
use std::time::{Duration, Instant};

fn time<T>(runs: usize, mut work: impl FnMut() -> T) -> (Duration, Duration) {
    let mut times: Vec<Duration> = (0..runs)
        .map(|_| {
            let start = Instant::now();
            std::hint::black_box(work());
            start.elapsed()
        })
        .collect();
    times.sort();
    (times[runs / 2], times[0])
}

fn main() {
    // The default size, and 1024² (the size the TAM issue's ≤ 1 s target was set for).
    for size in [TamParams::default().size, 1024] {
        let tam = TamParams {
            size,
            ..TamParams::default()
        };
        let (median, best) = time(7, || generate_tam(&tam).expect("default TAM"));
        let strokes = generate_tam(&tam).map(|t| t.strokes.len()).unwrap_or(0);
        println!(
            "tam: {} tones x {}^2, full mips, {strokes} strokes: median {:.3} s, best {:.3} s",
            tam.tones.len(),
            tam.size,
            median.as_secs_f64(),
            best.as_secs_f64()
        );
    }
    let paper = PaperParams::default();
    let (median, best) = time(7, || generate_paper(&paper).expect("default paper"));
    println!(
        "paper {}^2, full mips: median {:.3} s, best {:.3} s",
        paper.size,
        median.as_secs_f64(),
        best.as_secs_f64()
    );
}
