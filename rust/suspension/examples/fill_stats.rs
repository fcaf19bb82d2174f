//! Where the flops of the block Cholesky are: fill of `L` and the share of the factorization's
//! work (Σ over block columns of count², in 3×3 block products) in the last m columns, for a
//! random packing at φ = 0.78 with the simulator's pattern (pairs within the lubrication range
//! h_max = 0.5 plus the 0.15a skin).
//! `cargo run --release -p forcespace-suspension --example fill_stats -- N`
use forcespace_cell::{Cell, CellList};
use forcespace_suspension::block_cholesky::BlockCholesky;
use forcespace_suspension::{Params, random_packing};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map(|a| a.parse().expect("N: a positive integer")).unwrap_or(500);
    let p = random_packing(n, 0.78, 1, 5e-3).unwrap();
    let cell = Cell::lees_edwards(p.l, p.l, 0.0).unwrap();
    // The simulator's pattern: pairs within the lubrication range (1 + h_max/2)·(a_i + a_j) + skin.
    let params = Params::new(1.0);
    let (reach, skin) = (1.0 + 0.5 * params.h_max, params.skin);
    let list = CellList::new(&cell, 2.0 * 1.4 * reach + skin, &p.positions).unwrap();
    let pairs: Vec<(usize, usize)> = list
        .pairs()
        .into_iter()
        .filter(|q| q.r < (p.radii[q.i] + p.radii[q.j]) * reach + skin)
        .map(|q| (q.i.min(q.j), q.i.max(q.j)))
        .collect();
    let t = std::time::Instant::now();
    let c = BlockCholesky::new(n, &pairs).unwrap();
    println!("symbolic {:.2} ms, pairs {}", t.elapsed().as_secs_f64() * 1e3, pairs.len());
    let cc = c.column_counts();
    let fl: Vec<f64> = cc.iter().map(|&k| (k * k) as f64).collect();
    let tot: f64 = fl.iter().sum();
    let nnz: usize = cc.iter().sum();
    println!("L: {nnz} off-diagonal blocks, {:.1} per column, work {tot:.0} block products", nnz as f64 / n as f64);
    for m in [10, 20, 30, 40, 60, 80, 120, 200] {
        if m > n {
            break;
        }
        let tail: f64 = fl[n - m..].iter().sum();
        let tail_nnz: usize = cc[n - m..].iter().sum();
        println!(
            "last {m:4} columns: {:.1}% of the work, {} blocks in them (dense trailing triangle: {})",
            100.0 * tail / tot,
            tail_nnz,
            m * (m - 1) / 2
        );
    }
}
