fn main() {
    let p = mrpedal::params::SystemParams::default();
    let t0 = std::time::Instant::now();
    let r = mrpedal::experiments::run_all(&p);
    eprintln!("{:?}", t0.elapsed());
    println!("{}", serde_json::to_string_pretty(&r.to_json()).unwrap());
}
