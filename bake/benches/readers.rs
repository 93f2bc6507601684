//! Benchmark of the OBJ and PLY readers (issue #21): a torus written as OBJ (`v` and `f` lines,
//! as a scan exporter writes them), as ASCII PLY and as binary PLY (float positions, uchar +
//! uint triangle lists), read from disk and parsed, the file read alone beside it; and the weld of the mesh.
//! `cargo bench -p sketch-bake --bench readers` (add `-- 4000000` for other sizes).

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
        "{:>9} {:>10} {:>9} {:>10} {:>10} {:>11} {:>11} {:>9}",
        "format", "vertices", "MB", "read s", "parse s", "read MB/s", "parse MB/s", "weld s"
    );
    for &n in &sizes {
        let nv = ((n as f64 / 4.0).sqrt().round() as usize).max(3);
        let torus = sketch_testkit::torus(4 * nv, nv);
        for format in ["obj", "ply-ascii", "ply"] {
            let path = dir.join(format!("torus-{n}-{format}"));
            match format {
                "obj" => torus.write_obj(&path),
                "ply-ascii" => torus.write_ply_ascii(&path),
                _ => torus.write_ply(&path),
            }
            let mb = std::fs::metadata(&path).unwrap().len() as f64 / 1e6;
            let (mut reads, mut parses, mut welds) = (Vec::new(), Vec::new(), Vec::new());
            for _ in 0..5 {
                let t = Instant::now();
                let bytes = std::fs::read(&path).unwrap();
                reads.push(t.elapsed().as_secs_f64());
                let t = Instant::now();
                let mesh = match format {
                    "obj" => sketch_bake::mesh::parse_obj(std::str::from_utf8(&bytes).unwrap()),
                    _ => sketch_bake::mesh::parse_ply(&bytes, &Default::default()),
                }
                .unwrap();
                parses.push(t.elapsed().as_secs_f64());
                assert_eq!(mesh.positions.len(), 4 * nv * nv);
                let positions: Vec<glam::Vec3> = mesh.positions.iter().map(|&p| p.into()).collect();
                let t = Instant::now();
                let welded = sketch_bake::mesh::weld(&positions, 1e-6);
                welds.push(t.elapsed().as_secs_f64());
                assert_eq!(welded.positions.len(), positions.len());
            }
            let (read, parse, weld) = (median(reads), median(parses), median(welds));
            println!(
                "{format:>9} {:>10} {mb:>9.1} {read:>10.3} {parse:>10.3} {:>11.0} {:>11.0} {weld:>9.3}",
                4 * nv * nv,
                mb / read,
                mb / parse
            );
        }
    }
    println!("{:>10} {:>12} {:>9}", "soup of", "vertices", "weld s");
    for &n in &sizes {
        let nv = ((n as f64 / 4.0).sqrt().round() as usize).max(3);
        let torus = sketch_testkit::torus(4 * nv, nv);
        let soup: Vec<glam::Vec3> = torus
            .triangles
            .iter()
            .flat_map(|t| t.map(|i| torus.positions[i as usize]))
            .collect();
        let welds: Vec<f64> = (0..5)
            .map(|_| {
                let t = Instant::now();
                let welded = sketch_bake::mesh::weld(&soup, 1e-6);
                let seconds = t.elapsed().as_secs_f64();
                assert_eq!(welded.positions.len(), torus.positions.len());
                seconds
            })
            .collect();
        println!(
            "{:>10} {:>12} {:>9.3}",
            torus.positions.len(),
            soup.len(),
            median(welds)
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
