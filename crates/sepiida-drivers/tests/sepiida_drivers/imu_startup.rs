//! The LSM6DSOX start-up against a model of the part's timing, not a script: a reset that
//! takes a while to clear, and no sample until ~10 ms after the output data rate is set
//! (1/ODR at 104 Hz is 9.6 ms). Reading before then gives the registers' reset value, zero,
//! which is what made the self-test's gravity check fail on every boot.

use std::cell::Cell;
use std::rc::Rc;

use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::{ErrorKind, ErrorType, I2c, Operation};
use sepiida_drivers::lsm6dsox::{AxisMap, G, ImuError, ImuSettings, Lsm6dsox, Mounting};

const ADDRESS: u8 = 0x6A;

/// Simulated time, advanced only by the driver's delays (and a little by each transfer).
#[derive(Clone, Default)]
struct Time(Rc<Cell<f64>>);

impl DelayNs for Time {
    fn delay_ns(&mut self, ns: u32) {
        self.0.set(self.0.get() + f64::from(ns) * 1e-9);
    }
}

/// The part's registers and timing, as far as start-up goes.
struct FakeImu {
    time: Time,
    regs: [u8; 0x80],
    /// The reset finishes at this time.
    reset_done_s: f64,
    /// The first sample is there at this time (None: the ODR is not set).
    sample_at_s: Option<f64>,
    /// How long from the ODR write to the first sample (s).
    first_sample_s: f64,
}

impl FakeImu {
    fn new(time: Time, first_sample_s: f64) -> Self {
        let mut f = FakeImu {
            time,
            regs: [0; 0x80],
            reset_done_s: 0.0,
            sample_at_s: None,
            first_sample_s,
        };
        f.defaults();
        f
    }

    fn defaults(&mut self) {
        self.regs = [0; 0x80];
        self.regs[0x0F] = 0x6C; // WHO_AM_I
        self.regs[0x12] = 0x04; // CTRL3_C: IF_INC
        self.regs[0x18] = 0xE0; // CTRL9_XL
        self.sample_at_s = None;
    }

    fn now(&self) -> f64 {
        self.time.0.get()
    }

    fn resetting(&self) -> bool {
        self.now() < self.reset_done_s
    }

    fn sample_ready(&self) -> bool {
        self.sample_at_s.is_some_and(|t| self.now() >= t)
    }

    fn register(&self, reg: u8) -> u8 {
        match reg {
            0x12 if self.resetting() => self.regs[0x12] | 0x01,
            0x1E => {
                if self.sample_ready() {
                    0x03
                } else {
                    0x00
                }
            }
            // Level and still, chip face up: +1 g on z at ±4 g (8197 LSB), once a sample
            // exists; zero (the reset value) before.
            0x22..=0x2D => {
                if !self.sample_ready() {
                    return 0;
                }
                let raw: [i16; 6] = [2, -3, 1, 0, 0, 8197];
                let i = usize::from(reg - 0x22);
                raw[i / 2].to_le_bytes()[i % 2]
            }
            r => self.regs[usize::from(r)],
        }
    }

    fn set(&mut self, reg: u8, value: u8) {
        if self.resetting() {
            return; // ignored until the reset is done
        }
        match reg {
            0x12 if value & 0x01 != 0 => {
                self.defaults();
                self.reset_done_s = self.now() + 0.5e-3;
            }
            0x10 | 0x11 => {
                self.regs[usize::from(reg)] = value;
                let both = self.regs[0x10] >> 4 != 0 && self.regs[0x11] >> 4 != 0;
                self.sample_at_s = both.then(|| self.now() + self.first_sample_s);
            }
            r => self.regs[usize::from(r)] = value,
        }
    }
}

impl ErrorType for FakeImu {
    type Error = ErrorKind;
}

impl I2c for FakeImu {
    fn transaction(&mut self, address: u8, ops: &mut [Operation<'_>]) -> Result<(), ErrorKind> {
        assert_eq!(address, ADDRESS);
        // 400 kHz: a few bytes take ~100 µs.
        self.time.0.set(self.time.0.get() + 100e-6);
        let mut pointer = None;
        for op in ops {
            match op {
                Operation::Write(bytes) => {
                    pointer = Some(bytes[0]);
                    if bytes.len() == 2 {
                        self.set(bytes[0], bytes[1]);
                    }
                }
                Operation::Read(buf) => {
                    let start = pointer.expect("a register address first");
                    for (i, b) in buf.iter_mut().enumerate() {
                        *b = self.register(start + i as u8);
                    }
                }
            }
        }
        Ok(())
    }
}

fn settings() -> ImuSettings {
    ImuSettings {
        accel_range_g: 4,
        gyro_range_dps: 250,
        odr_hz: 104,
        mounting: Mounting::new(AxisMap::parse("+x").unwrap(), AxisMap::parse("-z").unwrap())
            .unwrap(),
    }
}

#[test]
fn the_first_read_after_start_up_is_a_real_sample() {
    let time = Time::default();
    let fake = FakeImu::new(time.clone(), 10e-3);
    let mut imu = Lsm6dsox::new(fake, ADDRESS, settings());
    imu.init(&mut time.clone()).unwrap();
    // The self-test reads right after init: gravity must be there.
    let r = imu.read_body().unwrap();
    let g = r.accel_m_s2.iter().map(|a| a * a).sum::<f64>().sqrt();
    assert!(
        (g - G).abs() < 0.02 * G,
        "|a| = {g} m/s² right after start-up"
    );
    let fake = imu.release();
    // ST's sequence left I3C off and block data update on, and took about the part's time.
    assert_eq!(fake.regs[0x18] & 0x02, 0x02, "I3C disabled");
    assert_eq!(fake.regs[0x12] & 0x40, 0x40, "BDU set");
    let t = time.0.get();
    assert!(
        (0.010..0.020).contains(&t),
        "start-up took {:.1} ms",
        t * 1e3
    );
}

#[test]
fn a_part_that_never_produces_a_sample_is_a_bounded_timeout() {
    let time = Time::default();
    let fake = FakeImu::new(time.clone(), f64::INFINITY);
    let mut imu = Lsm6dsox::new(fake, ADDRESS, settings());
    let e = imu.init(&mut time.clone()).unwrap_err();
    assert!(matches!(e, ImuError::Timeout { .. }), "{e}");
    assert!(e.to_string().contains("STATUS_REG"), "{e}");
    let t = time.0.get();
    assert!(t < 0.5, "gave up after {t} s");
    assert!(imu.read_body().is_err(), "not initialised");
}
