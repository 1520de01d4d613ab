//! Cost of one flight-software cycle: read every device, estimate, run the mission step,
//! control, command, supervise — with devices that answer instantly, so the figure is the
//! flight software's own. Target: under 20 µs (a 50 Hz cycle has 20 000 µs).

use criterion::{Criterion, criterion_group, criterion_main};
use sepiida_fsw::hal::{
    BallastPump, Battery, Clock, DeviceError, Devices, Imu, ImuSample, LeakDetector, MassActuator,
    PressureSample, PressureSensor,
};
use sepiida_fsw::params::Registry;
use sepiida_fsw::{FlightSoftware, Mission};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
use std::cell::Cell;
use std::hint::black_box;

struct T(Cell<f64>);
impl Clock for T {
    fn now_s(&self) -> f64 {
        self.0.get()
    }
}
struct P(u64);
impl PressureSensor for P {
    fn read(&mut self) -> Result<PressureSample, DeviceError> {
        self.0 += 1;
        Ok(PressureSample {
            pressure_pa: 150_000.0 + (self.0 % 7) as f64,
            temperature_c: 15.0,
        })
    }
}
struct I(u64);
impl Imu for I {
    fn read(&mut self) -> Result<ImuSample, DeviceError> {
        self.0 += 1;
        let th = 0.2 + 1e-4 * (self.0 % 5) as f64;
        Ok(ImuSample {
            accel_m_s2: [9.81 * th.sin(), -9.81 * th.cos()],
            gyro_y_rad_s: 0.001,
        })
    }
}
struct M(f64);
impl MassActuator for M {
    fn command_position(&mut self, r: f64) -> Result<(), DeviceError> {
        self.0 = r;
        Ok(())
    }
    fn position(&mut self) -> Result<Option<f64>, DeviceError> {
        Ok(Some(self.0))
    }
}
struct B(f64);
impl BallastPump for B {
    fn command_volume(&mut self, v: f64) -> Result<(), DeviceError> {
        self.0 = v;
        Ok(())
    }
    fn volume(&mut self) -> Result<f64, DeviceError> {
        Ok(self.0)
    }
}
struct L;
impl LeakDetector for L {
    fn leak(&mut self) -> Result<bool, DeviceError> {
        Ok(false)
    }
}
struct V;
impl Battery for V {
    fn voltage(&mut self) -> Result<f64, DeviceError> {
        Ok(12.3)
    }
}

fn cycle(c: &mut Criterion) {
    let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let text = include_str!("../../../missions/pitch-sine-model.toml");
    for (name, controller) in [("pid", "pid"), ("model", "model")] {
        let params = Registry::default();
        let mission = Mission::from_toml_str(
            &text.replace("\"model\"", &format!("\"{controller}\"")),
            &vehicle,
            params.values(),
        )
        .unwrap();
        let mut fsw = FlightSoftware::new(vehicle.clone(), params);
        fsw.load_mission(mission).unwrap();
        fsw.start_mission().unwrap();
        let clock = T(Cell::new(0.0));
        let (mut p, mut i, mut m, mut b) = (P(0), I(0), M(0.05), B(5e-4));
        // Into the sine step, where the controller works hardest.
        let mut k = 0u64;
        c.bench_function(&format!("fsw_cycle/{name}"), |bench| {
            bench.iter(|| {
                k += 1;
                clock.0.set(20.0 + (k % 10_000) as f64 * 0.02);
                let rec = fsw.step(&mut Devices {
                    clock: &clock,
                    pressure: &mut p,
                    imu: &mut i,
                    mass: &mut m,
                    pump: &mut b,
                    leak: &mut L,
                    battery: &mut V,
                });
                black_box(rec.mass_command_m)
            })
        });
        // The figure means something only if the mission was running the controller.
        assert_eq!(
            fsw.mode().kind(),
            sepiida_fsw::ModeKind::Mission,
            "{name}: the bench left the mission"
        );
    }
}

criterion_group!(benches, cycle);
criterion_main!(benches);
