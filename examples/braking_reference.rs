//! Braking times of the native simulation (`mrpedal::sim`, 1 ms), the
//! numbers the Python co-simulation tests compare with:
//! `cargo run --release --example braking_reference`

use mrpedal::params::SystemParams;
use mrpedal::scenario;
use mrpedal::sim::{self, RunOptions};
use mrpedal::vehicle::{FlywheelBench, QuarterCar, VehicleKind};

fn main() {
    for (label, kind) in [
        ("bench", VehicleKind::Bench(FlywheelBench::default())),
        (
            "quarter_car",
            VehicleKind::QuarterCar(QuarterCar::default()),
        ),
    ] {
        for name in ["emergency", "normal"] {
            let sc = scenario::by_name(name, 0).unwrap();
            let mut options = RunOptions::new(SystemParams::default());
            options.vehicle = Some(kind);
            let rec = sim::run(&sc, &options).unwrap();
            println!(
                "{label} {name}: braking time {:.3} s",
                rec.braking_time().unwrap_or(f64::NAN)
            );
        }
    }
}
