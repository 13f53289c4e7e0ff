use flexcut_fe::*;
use flexcut_reduce::ldlt::SparseLdlt;
use std::time::Instant;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let mesh = read_mesh(std::path::Path::new(&path), &ReadOptions::default()).unwrap();
    let dofs = DofSystem::new(&mesh, vec![], &[]).unwrap();
    let a = assemble(&mesh, &dofs, AssemblyOptions::default(), &|_| {}).unwrap();
    let coords = dofs.indep_coords(&mesh);
    let n = a.k.n();
    let vals: Vec<f64> = a.k.values.iter().zip(&a.m.values).map(|(k, m)| k + 39.0 * m).collect();
    let t = Instant::now();
    let mut f = SparseLdlt::analyze_with(&a.k.pattern, Some(&coords), faer::Par::rayon(0)).unwrap();
    println!("analyze {:?} nnz {} flops {:?}", t.elapsed(), f.factor_nnz(), f.factor_flops());
    if std::env::var_os("ONLY_ANALYZE").is_some() { return; }
    let t = Instant::now();
    f.factorize(&a.k.pattern, &vals).unwrap();
    println!("factorize {:?}", t.elapsed());
    let t = Instant::now();
    f.factorize(&a.k.pattern, &vals).unwrap();
    println!("factorize again {:?}", t.elapsed());
    let mut g = SparseLdlt::analyze_with(&a.k.pattern, Some(&coords), faer::Par::rayon(0)).unwrap();
    let t = Instant::now();
    g.factorize(&a.k.pattern, &vals).unwrap();
    println!("factorize fresh object {:?}", t.elapsed());
    drop(g);
    for p in [1usize, 8, 16] {
        let mut x = faer::Mat::<f64>::from_fn(n, p, |i, j| ((i * 7 + j) % 13) as f64);
        let t = Instant::now();
        f.solve_in_place(x.as_mut());
        println!("solve p={p} {:?}", t.elapsed());
    }
    {
        let p = 8;
        let xr = vec![1.0; n * p]; let mut yr = vec![0.0; n * p];
        let t = Instant::now();
        a.m.spmm_rowmajor(&xr, &mut yr, p);
        println!("spmm p=8 {:?}", t.elapsed());
        let x = faer::Mat::<f64>::from_fn(n, p, |i, j| ((i + j) % 7) as f64);
        let mut y = faer::Mat::<f64>::zeros(n, p);
        let t = Instant::now();
        flexcut_reduce::eigen::mat_m_times_pub(&a.m, x.as_ref(), &mut y);
        println!("mat_m_times p=8 {:?}", t.elapsed());
        let t = Instant::now();
        let mut g = faer::Mat::<f64>::zeros(p, p);
        faer::linalg::matmul::matmul(g.as_mut(), faer::Accum::Replace, x.transpose(), y.as_ref(), 1.0, faer::Par::rayon(0));
        println!("gram {:?}", t.elapsed());
    }
    let x = vec![1.0; n]; let mut y = vec![0.0; n];
    let t = Instant::now();
    for _ in 0..8 { a.m.matvec(&x, &mut y); }
    println!("8 matvecs {:?}", t.elapsed());
}
