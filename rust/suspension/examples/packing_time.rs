fn main() {
    for &(n, phi) in &[(500usize, 0.78f64), (500, 0.82), (2000, 0.82)] {
        let t = std::time::Instant::now();
        let r = forcespace_suspension::random_packing(n, phi, 3, 5e-3);
        println!("n={n} phi={phi}: {:?} in {:.2}s", r.as_ref().map(|p| p.l), t.elapsed().as_secs_f64());
    }
}
