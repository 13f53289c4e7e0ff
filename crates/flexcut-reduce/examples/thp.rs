use std::time::Instant;
fn main() {
    let len: usize = 664606053;
    for adv in [true, false] {
        let mut v: Vec<f64> = Vec::new();
        v.try_reserve_exact(len).unwrap();
        let ptr = v.as_mut_ptr() as usize;
        const PAGE: usize = 2 << 20;
        let start = ptr.div_ceil(PAGE) * PAGE;
        let end = (ptr + len * 8) / PAGE * PAGE;
        if adv {
            let r = unsafe { libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE) };
            println!("ptr {ptr:x} madvise {r}");
        }
        let t = Instant::now();
        v.resize(len, 0.0);
        println!("adv {adv} resize {:?}", t.elapsed());
        let t = Instant::now();
        v.iter_mut().for_each(|x| *x = 1.0);
        println!("again {:?}", t.elapsed());
        let s = std::fs::read_to_string("/proc/self/smaps_rollup").unwrap();
        for l in s.lines() { if l.contains("AnonHuge") { println!("{l}"); } }
    }
}
