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
    let (dense, _) = c.dense_tail();
    for tasks in [2, 4] {
        let (sub, top, tail) = c.schedule_split(tasks);
        let all: u64 = sub.iter().sum::<u64>() + top + tail;
        let par = sub.iter().max().copied().unwrap_or(0) + top + tail / tasks as u64;
        println!(
            "{tasks} tasks: subtrees {sub:?}, top {top}, dense-tail rows {tail} ({dense} columns): \
             sparse part {all} -> {par} block updates ({:.2}x)",
            all as f64 / par as f64
        );
    }
    // Time one numeric factorization of a diagonally dominant matrix on this pattern,
    // sequential and on a pool (medians of 30).
    let off: Vec<[[f64; 3]; 3]> = (0..pairs.len()).map(|p| [[0.1 + 1e-3 * (p % 7) as f64; 3]; 3]).collect();
    let diag: Vec<[[f64; 3]; 3]> = (0..n).map(|_| [[30.0, 0.1, 0.0], [0.1, 30.0, 0.0], [0.0, 0.0, 30.0]]).collect();
    let mut c = c;
    let time = |c: &mut BlockCholesky, pool: Option<&rayon::ThreadPool>| {
        let mut t: Vec<f64> = (0..30)
            .map(|_| {
                let t0 = std::time::Instant::now();
                c.factor_on(&diag, &off, pool).unwrap();
                t0.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        t.sort_by(f64::total_cmp);
        t[15]
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    for _ in 0..2 {
        println!(
            "numeric factorization: sequential {:.3} ms, 2 threads {:.3} ms",
            time(&mut c, None),
            time(&mut c, Some(&pool))
        );
    }
    let dense = forcespace_suspension::block_cholesky::BlockCholesky::with_dense_tail(
        n,
        &pairs,
        forcespace_suspension::block_cholesky::DenseTail::Off,
    )
    .unwrap();
    let mut dense = dense;
    println!("all-sparse (no dense tail), sequential {:.3} ms", time(&mut dense, None));
}
