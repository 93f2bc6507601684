//! Feature edges chained into polylines.

use glam::Vec3;
use std::collections::HashMap;

/// Where a polyline turns by more than this (radians) it ends, and another starts: a pencil
/// lifts at a corner, and a dash pattern need not run round it. A 16-sided circle turns by
/// 22.5° at each vertex and stays one chain.
const MAX_TURN: f32 = std::f32::consts::FRAC_PI_3;

/// `edges` (pairs of vertices of `positions`) as chains of vertices, each edge in exactly one
/// chain. A chain runs through vertices where exactly two of the edges meet and the line turns
/// by at most [`MAX_TURN`]; it ends anywhere else (an end, a junction, a corner). A closed loop
/// without such a vertex is one chain that ends on its first vertex. Deterministic: the same
/// edges in the same order give the same chains.
pub fn chains(edges: &[[u32; 2]], positions: &[Vec3]) -> Vec<Vec<u32>> {
    // The edges around each vertex the edges touch, in the order the edges come.
    let mut around: HashMap<u32, Vec<u32>> = HashMap::new();
    let mut vertices = Vec::new();
    for (e, &[a, b]) in edges.iter().enumerate() {
        for v in [a, b] {
            around
                .entry(v)
                .or_insert_with(|| {
                    vertices.push(v);
                    Vec::new()
                })
                .push(e as u32);
        }
    }
    let other = |e: u32, v: u32| {
        let [a, b] = edges[e as usize];
        if a == v {
            b
        } else {
            a
        }
    };
    let ends_chain = |v: u32| {
        let at = &around[&v];
        if at.len() != 2 {
            return true;
        }
        let p = positions[v as usize];
        let (before, after) = (
            p - positions[other(at[0], v) as usize],
            positions[other(at[1], v) as usize] - p,
        );
        let turn = before.angle_between(after);
        turn.is_nan() || turn > MAX_TURN
    };
    let mut used = vec![false; edges.len()];
    let mut out = Vec::new();
    let walk = |start: u32, first: u32, used: &mut Vec<bool>| {
        let mut chain = vec![start];
        let (mut v, mut e) = (start, first);
        loop {
            used[e as usize] = true;
            v = other(e, v);
            chain.push(v);
            if v == start || ends_chain(v) {
                break;
            }
            match around[&v].iter().find(|&&n| !used[n as usize]) {
                Some(&next) => e = next,
                None => break,
            }
        }
        chain
    };
    // Open chains first, from every vertex that ends one...
    for &v in &vertices {
        if ends_chain(v) {
            for &e in &around[&v] {
                if !used[e as usize] {
                    out.push(walk(v, e, &mut used));
                }
            }
        }
    }
    // ...then the loops that no such vertex breaks.
    for (e, &[a, _]) in edges.iter().enumerate() {
        if !used[e] {
            out.push(walk(a, e as u32, &mut used));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_a_corner_and_a_loop() {
        let p: Vec<Vec3> = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [2.0, 0.1, 0.0],
            [2.0, 1.0, 0.0], // a right-angled corner at 2
            [5.0, 5.0, 0.0],
            [6.0, 5.0, 0.0],
            [5.5, 6.0, 0.0], // a triangle: 120° turns, each vertex ends a chain
        ]
        .map(Vec3::from)
        .to_vec();
        let edges = [[1, 2], [0, 1], [2, 3], [4, 5], [5, 6], [6, 4]];
        // Each chain read from its lower end, in order.
        let mut chains: Vec<Vec<u32>> = chains(&edges, &p)
            .into_iter()
            .map(|mut c| {
                if c[0] > c[c.len() - 1] {
                    c.reverse();
                }
                c
            })
            .collect();
        chains.sort();
        assert_eq!(
            chains,
            vec![
                vec![0, 1, 2],
                vec![2, 3],
                vec![4, 5],
                vec![4, 6],
                vec![5, 6]
            ]
        );
    }

    #[test]
    fn a_smooth_loop_is_one_closed_chain() {
        let p: Vec<Vec3> = (0..16)
            .map(|i| {
                let a = i as f32 / 16.0 * std::f32::consts::TAU;
                Vec3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        let edges: Vec<[u32; 2]> = (0..16).map(|i| [i, (i + 1) % 16]).collect();
        let chains = chains(&edges, &p);
        assert_eq!(chains.len(), 1);
        assert_eq!(chains[0].len(), 17);
        assert_eq!(chains[0].first(), chains[0].last());
    }

    #[test]
    fn a_junction_of_three_ends_three_chains() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ]
        .map(Vec3::from)
        .to_vec();
        let chains = chains(&[[0, 1], [0, 2], [0, 3]], &p);
        assert_eq!(chains.len(), 3);
        assert!(chains.iter().all(|c| c.len() == 2 && c[0] == 0));
    }
}
