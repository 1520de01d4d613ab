//! The start-up self-test on mocked buses: a healthy vehicle arms and the flight software
//! runs a cycle on the drivers; each missing or faulty device is named and arming refused.
//! Every mock is checked with `done()`: the drivers sent exactly the scripted transactions.

use embedded_hal::i2c::{ErrorKind, NoAcknowledgeSource};
use embedded_hal_mock::eh1::delay::NoopDelay;
use embedded_hal_mock::eh1::digital::{Mock as Pin, State, Transaction as G};
use embedded_hal_mock::eh1::i2c::{Mock as I2c, Transaction as T};
use embedded_hal_mock::eh1::pwm::{Mock as Pwm, Transaction as P};
use sepiida_drivers::ms5837::{Model, Prom};
use sepiida_drivers::{Buses, DeviceConfig, Hardware, SelfTestReport, Status, selftest};
use sepiida_fsw::hal::Clock;
use sepiida_fsw::params::Registry;
use sepiida_fsw::{Device, FlightSoftware};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
use std::cell::Cell;
use std::rc::Rc;

const DEVICE_FILE: &str = include_str!("../../../../hardware/sepiida-pi2.toml");
const NACK: ErrorKind = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);

#[derive(Clone)]
struct FakeClock(Rc<Cell<f64>>);
impl Clock for FakeClock {
    fn now_s(&self) -> f64 {
        self.0.get()
    }
}

/// MS5837-30BA datasheet coefficients, version 0x1A, with a correct CRC.
fn prom() -> Prom {
    let mut words = [0x1A << 5, 34982, 36352, 20328, 22354, 26646, 26146];
    let crc = Prom { words }.computed_crc();
    words[0] |= u16::from(crc) << 12;
    Prom { words }
}
/// With those coefficients and the datasheet's D2 (19.81 °C): 1013.2 hPa.
const D1_SURFACE: u32 = 4_510_376;
/// The datasheet's D1: 3999.8 hPa, 30 m down.
const D1_DATASHEET: u32 = 4_958_179;
const D2: u32 = 6_815_414;

fn ms5837_init(p: &Prom) -> Vec<T> {
    let mut t = vec![T::write(0x76, vec![0x1E])];
    for (i, w) in p.words.iter().enumerate() {
        t.push(T::write(0x76, vec![0xA0 + 2 * i as u8]));
        t.push(T::read(0x76, w.to_be_bytes().to_vec()));
    }
    t
}

fn ms5837_measure(d1: u32) -> Vec<T> {
    vec![
        T::write(0x76, vec![0x48]),
        T::write(0x76, vec![0x00]),
        T::read(0x76, d1.to_be_bytes()[1..].to_vec()),
        T::write(0x76, vec![0x58]),
        T::write(0x76, vec![0x00]),
        T::read(0x76, D2.to_be_bytes()[1..].to_vec()),
    ]
}

fn imu_init(who: u8) -> Vec<T> {
    vec![
        T::write_read(0x6A, vec![0x0F], vec![who]),
        T::write(0x6A, vec![0x12, 0x01]),
        T::write_read(0x6A, vec![0x12], vec![0x04]),
        T::write_read(0x6A, vec![0x18], vec![0xE0]),
        T::write(0x6A, vec![0x18, 0xE2]),
        T::write(0x6A, vec![0x12, 0x44]),
        T::write(0x6A, vec![0x10, 0x48]),
        T::write(0x6A, vec![0x11, 0x40]),
        T::write_read(0x6A, vec![0x1E], vec![0x03]),
    ]
}

/// Level and still: +1 g on sensor z (±4 g: 8197 LSB), small gyro noise.
fn imu_level() -> T {
    let raw: [i16; 6] = [3, -2, 1, 0, 0, 8197];
    T::write_read(
        0x6A,
        vec![0x22],
        raw.iter().flat_map(|v| v.to_le_bytes()).collect(),
    )
}

fn adc_blocking(ch: u8, counts: i16) -> Vec<T> {
    let cfg = [0xC3 | (ch << 4), 0xE3];
    vec![
        T::write(0x48, vec![0x01, cfg[0], cfg[1]]),
        T::write_read(0x48, vec![0x01], vec![cfg[0], cfg[1]]),
        T::write_read(0x48, vec![0x00], counts.to_be_bytes().to_vec()),
    ]
}

/// 15.0 V through the 6:1 divider = 2.5 V = 20000 counts at ±4.096 V.
const BATTERY_COUNTS: i16 = 20000;
/// 1.65 V: half-way between volts_aft 0.33 and volts_fwd 2.97 → r_m = 5.08 cm.
const POT_COUNTS: i16 = 13200;

/// Everything scripted for one self-test, healthy unless a test changes it.
struct Script {
    pressure: Vec<T>,
    imu: Vec<T>,
    adc: Vec<T>,
    pwm: Vec<P>,
    enable: Vec<G>,
    direction: Vec<G>,
    full: Vec<G>,
    empty: Vec<G>,
    leak: Vec<G>,
}

impl Script {
    fn healthy() -> Self {
        let p = prom();
        let mut adc = adc_blocking(0, BATTERY_COUNTS);
        adc.extend(adc_blocking(1, POT_COUNTS));
        Script {
            pressure: [ms5837_init(&p), ms5837_measure(D1_SURFACE)].concat(),
            imu: [imu_init(0x6C), vec![imu_level()]].concat(),
            adc,
            // Commanded to where the potentiometer says it is: 5.08 cm = 1.5 ms = 1500/20000.
            pwm: vec![P::max_duty_cycle(20_000), P::set_duty_cycle(1500)],
            enable: vec![G::set(State::Low)],
            direction: vec![],
            // Active-low switches, both open (high): once for the check, once for volume().
            full: vec![G::get(State::High); 2],
            empty: vec![G::get(State::High); 2],
            leak: vec![G::get(State::Low); 3],
        }
    }
}

struct Mocks {
    i2c: [I2c; 3],
    pwm: Pwm,
    pins: [Pin; 5],
}

impl Mocks {
    fn done(&mut self) {
        self.i2c.iter_mut().for_each(|m| m.done());
        self.pwm.done();
        self.pins.iter_mut().for_each(|m| m.done());
    }

    fn extend(&mut self, s: Script) {
        let [p, i, a] = &mut self.i2c;
        p.update_expectations(&s.pressure);
        i.update_expectations(&s.imu);
        a.update_expectations(&s.adc);
        self.pwm.update_expectations(&s.pwm);
        let [en, dir, full, empty, leak] = &mut self.pins;
        en.update_expectations(&s.enable);
        dir.update_expectations(&s.direction);
        full.update_expectations(&s.full);
        empty.update_expectations(&s.empty);
        leak.update_expectations(&s.leak);
    }
}

type Hw = Hardware<I2c, Pwm, Pin, Pin, FakeClock>;

fn build(s: &Script, clock: FakeClock) -> (Hw, Mocks) {
    build_with(DEVICE_FILE, s, clock)
}

fn build_with(device_file: &str, s: &Script, clock: FakeClock) -> (Hw, Mocks) {
    let cfg = DeviceConfig::from_toml_str(device_file, "hardware/sepiida-pi2.toml").unwrap();
    let m = Mocks {
        i2c: [I2c::new(&s.pressure), I2c::new(&s.imu), I2c::new(&s.adc)],
        pwm: Pwm::new(&s.pwm),
        pins: [
            Pin::new(&s.enable),
            Pin::new(&s.direction),
            Pin::new(&s.full),
            Pin::new(&s.empty),
            Pin::new(&s.leak),
        ],
    };
    let buses = Buses {
        pressure_i2c: m.i2c[0].clone(),
        imu_i2c: m.i2c[1].clone(),
        adc_i2c: m.i2c[2].clone(),
        mass_pwm: m.pwm.clone(),
        pump_enable: m.pins[0].clone(),
        pump_direction: m.pins[1].clone(),
        pump_full_stop: Some(m.pins[2].clone()),
        pump_empty_stop: Some(m.pins[3].clone()),
        leak: m.pins[4].clone(),
    };
    (Hardware::new(&cfg, buses, clock), m)
}

fn run(s: Script) -> SelfTestReport {
    let (mut hw, mut mocks) = build(&s, FakeClock(Rc::new(Cell::new(0.0))));
    let report = selftest(&mut hw, &mut NoopDelay);
    mocks.done();
    report
}

fn fault_detail(r: &SelfTestReport, device: Device) -> String {
    let c = r.worst(device).unwrap();
    assert_eq!(c.status, Status::Fault, "{device}: {r}");
    c.detail.clone()
}

#[test]
fn healthy_vehicle_arms_and_flies_a_cycle() {
    let clock = FakeClock(Rc::new(Cell::new(0.0)));
    let s = Script::healthy();
    let (mut hw, mut mocks) = build(&s, clock.clone());
    let report = selftest(&mut hw, &mut NoopDelay);
    assert!(report.arming_allowed(), "{report}");
    assert!(report.to_string().ends_with("arming allowed"));
    assert!(report.to_string().contains("1013.2 hPa"), "{report}");
    assert!(report.to_string().contains("15.00 V"), "{report}");
    // No end stop closed: the bladder volume is an assumption, which is a warning.
    assert_eq!(report.worst(Device::Pump).unwrap().status, Status::Warning);
    mocks.done();

    // One 50 Hz cycle of the flight software on the drivers, idle on deck.
    let step = Script {
        // Pressure starts its first non-blocking conversion (D1); the self-test's sample serves.
        pressure: vec![T::write(0x76, vec![0x48])],
        imu: vec![imu_level()],
        adc: vec![
            // Battery: scan starts AIN0.
            T::write(0x48, vec![0x01, 0xC3, 0xE3]),
            // Mass position: AIN0 done → read it, start AIN1.
            T::write_read(0x48, vec![0x01], vec![0xC3, 0xE3]),
            T::write_read(0x48, vec![0x00], BATTERY_COUNTS.to_be_bytes().to_vec()),
            T::write(0x48, vec![0x01, 0xD3, 0xE3]),
        ],
        // Idle holds the measured 5.08 cm: same duty as the self-test wrote, no write.
        pwm: vec![],
        enable: vec![],
        direction: vec![],
        full: vec![G::get(State::High); 2],
        empty: vec![G::get(State::High); 2],
        leak: vec![G::get(State::Low)],
    };
    mocks.extend(step);
    clock.0.set(0.02);
    let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let mut fsw = FlightSoftware::new(vehicle, Registry::default());
    let rec = fsw.step(&mut hw.devices());
    assert_eq!(rec.mode, sepiida_fsw::ModeKind::Idle);
    assert!((rec.mass_position_m.unwrap() - 0.0508).abs() < 1e-9);
    assert!((rec.battery_v.unwrap() - 15.0).abs() < 1e-9);
    assert!((rec.bladder_volume_m3.unwrap() - 500e-6).abs() < 1e-12);
    let faults: Vec<_> = rec
        .events
        .iter()
        .filter(|e| matches!(e, sepiida_fsw::Event::DeviceFault(_)))
        .collect();
    assert!(faults.is_empty(), "{faults:?}");
    assert!(rec.depth.validity.is_valid(), "{:?}", rec.depth);
    mocks.done();
}

#[test]
fn missing_ms5837_is_named_and_refuses_arming() {
    let mut s = Script::healthy();
    s.pressure = vec![T::write(0x76, vec![0x1E]).with_error(NACK)];
    let r = run(s);
    assert!(!r.arming_allowed());
    assert_eq!(r.faulty_devices(), [Device::Pressure]);
    let d = fault_detail(&r, Device::Pressure);
    assert!(
        d.contains("MS5837-30BA at 0x76") && d.contains("missing"),
        "{d}"
    );
    assert!(r.to_string().ends_with("arming refused: pressure"), "{r}");
}

#[test]
fn corrupt_ms5837_prom_is_named() {
    let mut p = prom();
    p.words[2] ^= 0x0001;
    let mut s = Script::healthy();
    s.pressure = ms5837_init(&p);
    let r = run(s);
    assert_eq!(r.faulty_devices(), [Device::Pressure]);
    assert!(fault_detail(&r, Device::Pressure).contains("CRC"));
}

#[test]
fn pressure_away_from_the_surface_refuses_arming() {
    let mut s = Script::healthy();
    s.pressure = [ms5837_init(&prom()), ms5837_measure(D1_DATASHEET)].concat();
    let r = run(s);
    assert_eq!(r.faulty_devices(), [Device::Pressure]);
    assert!(fault_detail(&r, Device::Pressure).contains("3999.8 hPa is not a surface pressure"));
}

#[test]
fn device_file_saying_02ba_on_a_30ba_is_flagged() {
    let text = DEVICE_FILE.replacen("model = \"30BA\"", "model = \"02BA\"", 1);
    assert_eq!(Model::from_prom_version(prom().words[0]), Some(Model::Ba30));
    let (mut hw, mut mocks) = build_with(
        &text,
        &Script::healthy(),
        FakeClock(Rc::new(Cell::new(0.0))),
    );
    let r = selftest(&mut hw, &mut NoopDelay);
    mocks.done();
    let warned = r.checks.iter().any(|c| {
        c.device == Device::Pressure
            && c.status == Status::Warning
            && c.detail.contains("PROM version says MS5837-30BA")
    });
    assert!(warned, "{r}");
}

#[test]
fn wrong_who_am_i_is_named() {
    let mut s = Script::healthy();
    s.imu = vec![T::write_read(0x6A, vec![0x0F], vec![0x6B])];
    let r = run(s);
    assert_eq!(r.faulty_devices(), [Device::Imu]);
    assert!(fault_detail(&r, Device::Imu).contains("WHO_AM_I = 0x6B, expected 0x6C"));
}

#[test]
fn accelerometer_not_reading_gravity_is_named() {
    let mut s = Script::healthy();
    let raw: [i16; 6] = [0, 0, 0, 0, 0, 2000]; // 0.24 g
    s.imu = [
        imu_init(0x6C),
        vec![T::write_read(
            0x6A,
            vec![0x22],
            raw.iter().flat_map(|v| v.to_le_bytes()).collect(),
        )],
    ]
    .concat();
    let r = run(s);
    assert_eq!(r.faulty_devices(), [Device::Imu]);
    assert!(fault_detail(&r, Device::Imu).contains("gravity"));
}

#[test]
fn wet_leak_probe_is_named() {
    let mut s = Script::healthy();
    s.leak = vec![G::get(State::High); 3];
    let r = run(s);
    assert_eq!(r.faulty_devices(), [Device::Leak]);
    assert!(fault_detail(&r, Device::Leak).contains("wet"));
}

#[test]
fn low_battery_is_named() {
    let mut s = Script::healthy();
    // 12.0 V: 2.0 V at AIN0.
    s.adc = [adc_blocking(0, 16000), adc_blocking(1, POT_COUNTS)].concat();
    let r = run(s);
    assert_eq!(r.faulty_devices(), [Device::Battery]);
    assert!(fault_detail(&r, Device::Battery).contains("12.00 V is below the 13.20 V"));
}

#[test]
fn missing_adc_names_battery_and_mass_feedback() {
    let mut s = Script::healthy();
    s.adc = vec![T::write(0x48, vec![0x01, 0xC3, 0xE3]).with_error(NACK)];
    let r = run(s);
    assert_eq!(r.faulty_devices(), [Device::Battery, Device::Mass]);
    assert!(fault_detail(&r, Device::Battery).contains("ADS1115 at 0x48"));
}

#[test]
fn both_end_stops_closed_is_named() {
    let mut s = Script::healthy();
    s.full = vec![G::get(State::Low)];
    s.empty = vec![G::get(State::Low)];
    let r = run(s);
    assert_eq!(r.faulty_devices(), [Device::Pump]);
    assert!(fault_detail(&r, Device::Pump).contains("both end stops"));
}

#[test]
fn several_faults_are_all_named() {
    let mut s = Script::healthy();
    s.pressure = vec![T::write(0x76, vec![0x1E]).with_error(NACK)];
    s.imu = vec![T::write_read(0x6A, vec![0x0F], vec![0]).with_error(NACK)];
    s.leak = vec![G::get(State::High); 3];
    let r = run(s);
    assert_eq!(
        r.faulty_devices(),
        [Device::Pressure, Device::Imu, Device::Leak]
    );
    assert!(
        r.to_string()
            .ends_with("arming refused: pressure, imu, leak"),
        "{r}"
    );
}
