fn main() {
    iodsim_models::link();
    let t = std::time::Instant::now();
    for _ in 0..2000 {
        let r = iodsim_core::registry::Registry::build().unwrap();
        std::hint::black_box(&r);
    }
    println!("per build {:?}", t.elapsed() / 2000);
}
