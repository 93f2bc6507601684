//! Benchmark of the OBJ reader (issue #21): a torus written as OBJ (`v` and `f` lines, as a scan
//! exporter writes them), read from disk and parsed; the file read alone beside it.
//! `cargo bench -p sketch-bake --bench obj` (add `-- 4000000` for other sizes).

use std::time::Instant;

fn median(mut times: Vec<f64>) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![1_000_000]
    } else {
        sizes
    };
    let dir = std::env::temp_dir().join(format!("sketch-obj-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    println!(
        "{:>10} {:>9} {:>10} {:>10} {:>11} {:>11}",
        "vertices", "MB", "read s", "parse s", "read MB/s", "parse MB/s"
    );
    for &n in &sizes {
        let nv = ((n as f64 / 4.0).sqrt().round() as usize).max(3);
        let path = dir.join(format!("torus-{n}.obj"));
        sketch_testkit::torus(4 * nv, nv).write_obj(&path);
        let mb = std::fs::metadata(&path).unwrap().len() as f64 / 1e6;
        let (mut reads, mut parses) = (Vec::new(), Vec::new());
        for _ in 0..5 {
            let t = Instant::now();
            let bytes = std::fs::read(&path).unwrap();
            reads.push(t.elapsed().as_secs_f64());
            let t = Instant::now();
            let text = std::str::from_utf8(&bytes).unwrap();
            let mesh = sketch_bake::mesh::parse_obj(text).unwrap();
            parses.push(t.elapsed().as_secs_f64());
            assert_eq!(mesh.positions.len(), 4 * nv * nv);
        }
        let (read, parse) = (median(reads), median(parses));
        println!(
            "{:>10} {mb:>9.1} {read:>10.3} {parse:>10.3} {:>11.0} {:>11.0}",
            4 * nv * nv,
            mb / read,
            mb / parse
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
