// Over 800 lines on purpose: one driver, one job, walked by its module doc; a third is tests.
//! MS5837 pressure sensor (TE Connectivity; Blue Robotics Bar30 = 30BA, Bar02 = 02BA).
//!
//! Our own driver: the published `ms5837` crate reads the ADC without waiting for the
//! conversion, drops the datasheet's 2^21 and 2^13 divisors and knows only the 30BA
//! (docs/decisions.md, "What the crate survey found").
//!
//! ## Not blocking the 50 Hz loop
//! A conversion at OSR 8192 takes up to 18.08 ms and a sample needs two (D1 pressure, D2
//! temperature): 36 ms of waiting inside a 20 ms cycle would blow the deadline. So the
//! flight path never waits: [`Ms5837::poll`] reads the conversion started on the previous
//! call (if its datasheet time has passed), starts the next one and returns at once, a few
//! hundred µs of bus traffic. One conversion runs per cycle; temperature changes slowly, so
//! only one in `temperature_every + 1` conversions is a D2 and pressure comes at about
//! 45 Hz (`temperature_every = 10`) with full OSR-8192 resolution (0.2 mbar ≈ 2 mm of water).
//! Blocking with the OSR wait ([`Ms5837::measure_blocking`]) is for start-up only.
//!
//! ## Arithmetic
//! The datasheet's "/2^n" are arithmetic right shifts: with them its worked example gives
//! TEMP = 1981 exactly, while C-style truncating division (as in the Blue Robotics Arduino
//! library) gives 1982. We follow the datasheet.

use crate::bus::BusError;
use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;
use sepiida_fsw::hal::{Clock, Device, DeviceError, PressureSample, PressureSensor};
use thiserror::Error;

/// The MS5837's only I2C address.
pub const ADDRESS: u8 = 0x76;

const CMD_RESET: u8 = 0x1E;
const CMD_ADC_READ: u8 = 0x00;
const CMD_PROM_READ: u8 = 0xA0;
const CMD_CONVERT_D1: u8 = 0x40;
const CMD_CONVERT_D2: u8 = 0x50;
/// The datasheet's reset time is 2.8 ms; 10 ms leaves margin and happens once at start-up.
const RESET_WAIT_MS: u32 = 10;

/// Which MS5837: they share the protocol but not the compensation constants. Written
/// `"30BA"` or `"02BA"` in the device file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
pub enum Model {
    /// MS5837-30BA, 0–30 bar (Bar30): P in units of 0.1 mbar.
    #[serde(rename = "30BA")]
    Ba30,
    /// MS5837-02BA, 0.3–1.2 bar (Bar02): P in units of 0.01 mbar.
    #[serde(rename = "02BA")]
    Ba02,
}

impl Model {
    /// Name as on the datasheet.
    pub fn name(self) -> &'static str {
        match self {
            Model::Ba30 => "MS5837-30BA",
            Model::Ba02 => "MS5837-02BA",
        }
    }

    /// The model a PROM word 0 names (bits 11..5, "version"), if it is one we know. Values
    /// from the datasheets as used by Blue Robotics: 0x00 and 0x15 are 02BA, 0x1A is 30BA.
    pub fn from_prom_version(word0: u16) -> Option<Model> {
        match (word0 >> 5) & 0x7F {
            0x00 | 0x15 => Some(Model::Ba02),
            0x1A => Some(Model::Ba30),
            _ => None,
        }
    }

    /// Pascal per unit of the compensated P.
    fn pa_per_count(self) -> f64 {
        match self {
            Model::Ba30 => 10.0,
            Model::Ba02 => 1.0,
        }
    }

    /// The datasheet's "maximum values for calculation" for P (in P's units): outside them
    /// the reading is not a pressure this part can measure.
    fn p_range(self) -> (i64, i64) {
        match self {
            Model::Ba30 => (0, 300_000),
            Model::Ba02 => (1_000, 120_000),
        }
    }
}

/// Oversampling ratio: resolution against conversion time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Osr {
    /// OSR 256.
    Osr256,
    /// OSR 512.
    Osr512,
    /// OSR 1024.
    Osr1024,
    /// OSR 2048.
    Osr2048,
    /// OSR 4096.
    Osr4096,
    /// OSR 8192 (finest; needs the 02BA or a 30BA with the 8192 command).
    Osr8192,
}

impl Osr {
    /// The OSR from its number (256 … 8192).
    pub fn from_ratio(ratio: u32) -> Option<Osr> {
        Some(match ratio {
            256 => Osr::Osr256,
            512 => Osr::Osr512,
            1024 => Osr::Osr1024,
            2048 => Osr::Osr2048,
            4096 => Osr::Osr4096,
            8192 => Osr::Osr8192,
            _ => return None,
        })
    }

    fn command_offset(self) -> u8 {
        match self {
            Osr::Osr256 => 0x0,
            Osr::Osr512 => 0x2,
            Osr::Osr1024 => 0x4,
            Osr::Osr2048 => 0x6,
            Osr::Osr4096 => 0x8,
            Osr::Osr8192 => 0xA,
        }
    }

    /// Maximum conversion time (µs), MS5837-30BA datasheet table (the 02BA's are shorter, so
    /// these are safe for both).
    pub fn max_conversion_us(self) -> u32 {
        match self {
            Osr::Osr256 => 600,
            Osr::Osr512 => 1_170,
            Osr::Osr1024 => 2_280,
            Osr::Osr2048 => 4_540,
            Osr::Osr4096 => 9_040,
            Osr::Osr8192 => 18_080,
        }
    }
}

/// Why the MS5837 gave no sample.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Ms5837Error {
    /// The I2C transfer failed (a missing device is [`BusError::NotFound`]).
    #[error("{model} at 0x{address:02X}: {error}")]
    Bus {
        /// Which part.
        model: &'static str,
        /// Its address.
        address: u8,
        /// What the bus said.
        error: BusError,
    },
    /// The PROM failed its CRC-4: the calibration cannot be trusted.
    #[error("{model}: PROM CRC mismatch (stored 0x{stored:X}, computed 0x{computed:X})")]
    Crc {
        /// Which part.
        model: &'static str,
        /// CRC in PROM word 0.
        stored: u8,
        /// CRC of the words read.
        computed: u8,
    },
    /// The ADC read returned 0, which the datasheet says means the conversion had not
    /// finished (or the part reset).
    #[error("{model}: {which} conversion read back 0 (not finished, or the sensor reset)")]
    AdcZero {
        /// Which part.
        model: &'static str,
        /// "D1" or "D2".
        which: &'static str,
    },
    /// The compensated value is outside what the part can measure.
    #[error("{model}: {what} = {value} out of range, allowed {allowed}")]
    OutOfRange {
        /// Which part.
        model: &'static str,
        /// "pressure" or "temperature".
        what: &'static str,
        /// The value (mbar or °C).
        value: f64,
        /// The allowed range, with unit.
        allowed: &'static str,
    },
    /// No PROM read yet ([`Ms5837::init`] not called or failed).
    #[error("{model}: not initialised")]
    NotInitialised {
        /// Which part.
        model: &'static str,
    },
}

/// The six calibration coefficients C1…C6 and PROM word 0 (CRC and version).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Prom {
    /// PROM words 0…6 as read; `words[1]` is C1 … `words[6]` is C6.
    pub words: [u16; 7],
}

impl Prom {
    /// Coefficient Cn (n = 1…6) as i64 for the arithmetic.
    fn c(&self, n: usize) -> i64 {
        i64::from(self.words[n])
    }

    /// The CRC-4 stored in the top nibble of word 0.
    pub fn stored_crc(&self) -> u8 {
        (self.words[0] >> 12) as u8
    }

    /// The CRC-4 of the PROM as the MS5837 datasheet defines it: word 0 with its CRC nibble
    /// cleared, words 1–6, and an eighth word of zero.
    pub fn computed_crc(&self) -> u8 {
        let mut w = [0u16; 8];
        w[..7].copy_from_slice(&self.words);
        w[0] &= 0x0FFF;
        crc4(&w)
    }
}

/// CRC-4 (polynomial x⁴ + x + 1) over eight 16-bit words, most significant byte first: the
/// algorithm of Measurement Specialties AN520 shared by the MS56xx/MS58xx family. Callers
/// clear the CRC's own bits first (where they are depends on the part).
pub fn crc4(words: &[u16; 8]) -> u8 {
    let mut rem: u16 = 0;
    for i in 0..16 {
        let byte = if i % 2 == 1 {
            words[i >> 1] & 0x00FF
        } else {
            words[i >> 1] >> 8
        };
        rem ^= byte;
        for _ in 0..8 {
            rem = if rem & 0x8000 != 0 {
                (rem << 1) ^ 0x3000
            } else {
                rem << 1
            };
        }
    }
    ((rem >> 12) & 0xF) as u8
}

/// Every intermediate of the datasheet's calculation, so a test can check each one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Compensation {
    /// dT = D2 − C5·2⁸.
    pub dt: i64,
    /// Temperature (0.01 °C), after second order if applied.
    pub temp: i64,
    /// Offset at actual temperature, after second order if applied.
    pub off: i64,
    /// Sensitivity at actual temperature, after second order if applied.
    pub sens: i64,
    /// Compensated pressure (30BA: 0.1 mbar; 02BA: 0.01 mbar).
    pub p: i64,
}

/// First-order compensation (datasheet "pressure and temperature calculation").
pub fn compensate_first_order(model: Model, prom: &Prom, d1: u32, d2: u32) -> Compensation {
    let (d1, d2) = (i64::from(d1), i64::from(d2));
    let dt = d2 - (prom.c(5) << 8);
    let temp = 2000 + ((dt * prom.c(6)) >> 23);
    let (off, sens) = match model {
        Model::Ba30 => (
            (prom.c(2) << 16) + ((prom.c(4) * dt) >> 7),
            (prom.c(1) << 15) + ((prom.c(3) * dt) >> 8),
        ),
        Model::Ba02 => (
            (prom.c(2) << 17) + ((prom.c(4) * dt) >> 6),
            (prom.c(1) << 16) + ((prom.c(3) * dt) >> 7),
        ),
    };
    let p = pressure(model, d1, sens, off);
    Compensation {
        dt,
        temp,
        off,
        sens,
        p,
    }
}

fn pressure(model: Model, d1: i64, sens: i64, off: i64) -> i64 {
    let shift = match model {
        Model::Ba30 => 13,
        Model::Ba02 => 15,
    };
    (((d1 * sens) >> 21) - off) >> shift
}

/// First- then second-order compensation (datasheet "second order temperature
/// compensation"; the constants as in the Blue Robotics reference library, with the
/// datasheet's thresholds TEMP < 20 °C and < −15 °C).
pub fn compensate(model: Model, prom: &Prom, d1: u32, d2: u32) -> Compensation {
    let first = compensate_first_order(model, prom, d1, d2);
    let (dt, temp) = (first.dt, first.temp);
    let t20 = (temp - 2000) * (temp - 2000);
    let (ti, offi, sensi) = match model {
        Model::Ba30 if temp < 2000 => {
            let (mut offi, mut sensi) = ((3 * t20) >> 1, (5 * t20) >> 3);
            if temp < -1500 {
                let t15 = (temp + 1500) * (temp + 1500);
                offi += 7 * t15;
                sensi += 4 * t15;
            }
            ((3 * dt * dt) >> 33, offi, sensi)
        }
        Model::Ba30 => ((2 * dt * dt) >> 37, t20 >> 4, 0),
        Model::Ba02 if temp < 2000 => ((11 * dt * dt) >> 35, (31 * t20) >> 3, (63 * t20) >> 5),
        Model::Ba02 => (0, 0, 0),
    };
    let (off, sens) = (first.off - offi, first.sens - sensi);
    Compensation {
        dt,
        temp: temp - ti,
        off,
        sens,
        p: pressure(model, i64::from(d1), sens, off),
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Conversion {
    D1,
    D2,
}

/// An MS5837 on an I2C bus.
pub struct Ms5837<I2C> {
    i2c: I2C,
    model: Model,
    osr: Osr,
    temperature_every: u32,
    prom: Option<Prom>,
    running: Option<(Conversion, f64)>,
    d2: Option<u32>,
    d1_since_d2: u32,
    latest: Option<(PressureSample, f64)>,
}

impl<I2C: I2c> Ms5837<I2C> {
    /// A driver for `model` at OSR `osr`, reading temperature once per `temperature_every`
    /// pressure conversions. Nothing is sent until [`init`](Self::init).
    pub fn new(i2c: I2C, model: Model, osr: Osr, temperature_every: u32) -> Self {
        Self {
            i2c,
            model,
            osr,
            temperature_every: temperature_every.max(1),
            prom: None,
            running: None,
            d2: None,
            d1_since_d2: 0,
            latest: None,
        }
    }

    /// Which part.
    pub fn model(&self) -> Model {
        self.model
    }

    /// The PROM, once read.
    pub fn prom(&self) -> Option<&Prom> {
        self.prom.as_ref()
    }

    fn bus(&self, error: BusError) -> Ms5837Error {
        Ms5837Error::Bus {
            model: self.model.name(),
            address: ADDRESS,
            error,
        }
    }

    fn write(&mut self, cmd: u8) -> Result<(), Ms5837Error> {
        self.i2c
            .write(ADDRESS, &[cmd])
            .map_err(|e| self.bus(BusError::from_hal(e)))
    }

    /// Reset, read the PROM and check its CRC (start-up; waits 10 ms for the reset).
    pub fn init(&mut self, delay: &mut impl DelayNs) -> Result<Prom, Ms5837Error> {
        self.prom = None;
        self.running = None;
        self.d2 = None;
        self.latest = None;
        self.write(CMD_RESET)?;
        delay.delay_ms(RESET_WAIT_MS);
        let mut words = [0u16; 7];
        for (i, word) in words.iter_mut().enumerate() {
            self.write(CMD_PROM_READ + 2 * i as u8)?;
            let mut buf = [0u8; 2];
            self.i2c
                .read(ADDRESS, &mut buf)
                .map_err(|e| self.bus(BusError::from_hal(e)))?;
            *word = u16::from_be_bytes(buf);
        }
        let prom = Prom { words };
        let (stored, computed) = (prom.stored_crc(), prom.computed_crc());
        if stored != computed {
            return Err(Ms5837Error::Crc {
                model: self.model.name(),
                stored,
                computed,
            });
        }
        self.prom = Some(prom);
        Ok(prom)
    }

    fn start(&mut self, which: Conversion, now_s: f64) -> Result<(), Ms5837Error> {
        let base = match which {
            Conversion::D1 => CMD_CONVERT_D1,
            Conversion::D2 => CMD_CONVERT_D2,
        };
        self.write(base + self.osr.command_offset())?;
        let ready = now_s + f64::from(self.osr.max_conversion_us()) * 1e-6;
        self.running = Some((which, ready));
        Ok(())
    }

    fn read_adc(&mut self, which: Conversion) -> Result<u32, Ms5837Error> {
        self.write(CMD_ADC_READ)?;
        let mut buf = [0u8; 3];
        self.i2c
            .read(ADDRESS, &mut buf)
            .map_err(|e| self.bus(BusError::from_hal(e)))?;
        let value = u32::from_be_bytes([0, buf[0], buf[1], buf[2]]);
        if value == 0 {
            return Err(Ms5837Error::AdcZero {
                model: self.model.name(),
                which: match which {
                    Conversion::D1 => "D1",
                    Conversion::D2 => "D2",
                },
            });
        }
        Ok(value)
    }

    /// Compensate and range-check one D1/D2 pair.
    pub fn sample(&self, d1: u32, d2: u32) -> Result<PressureSample, Ms5837Error> {
        let prom = self.prom.as_ref().ok_or(Ms5837Error::NotInitialised {
            model: self.model.name(),
        })?;
        let c = compensate(self.model, prom, d1, d2);
        if !(-4000..=8500).contains(&c.temp) {
            return Err(Ms5837Error::OutOfRange {
                model: self.model.name(),
                what: "temperature",
                value: c.temp as f64 / 100.0,
                allowed: "-40 to 85 °C",
            });
        }
        let (lo, hi) = self.model.p_range();
        if !(lo..=hi).contains(&c.p) {
            return Err(Ms5837Error::OutOfRange {
                model: self.model.name(),
                what: "pressure",
                value: c.p as f64 * self.model.pa_per_count() / 100.0,
                allowed: match self.model {
                    Model::Ba30 => "0 to 30000 mbar",
                    Model::Ba02 => "10 to 1200 mbar",
                },
            });
        }
        Ok(PressureSample {
            pressure_pa: c.p as f64 * self.model.pa_per_count(),
            temperature_c: c.temp as f64 / 100.0,
        })
    }

    /// One full D1 + D2 measurement, waiting the OSR's conversion time for each (start-up and
    /// self-test only: up to 36 ms at OSR 8192). The sample becomes the latest, stamped
    /// `now_s`, so the first flight cycle has a pressure before its own conversion is done.
    pub fn measure_blocking(
        &mut self,
        delay: &mut impl DelayNs,
        now_s: f64,
    ) -> Result<PressureSample, Ms5837Error> {
        if self.prom.is_none() {
            return Err(Ms5837Error::NotInitialised {
                model: self.model.name(),
            });
        }
        self.running = None;
        let mut raw = [0u32; 2];
        for (slot, which) in raw.iter_mut().zip([Conversion::D1, Conversion::D2]) {
            self.start(which, 0.0)?;
            delay.delay_us(self.osr.max_conversion_us());
            *slot = self.read_adc(which)?;
        }
        self.running = None;
        self.d2 = Some(raw[1]);
        self.d1_since_d2 = 0;
        let s = self.sample(raw[0], raw[1])?;
        self.latest = Some((s, now_s));
        Ok(s)
    }

    /// Advance the conversion schedule without waiting (see the module doc). Returns a new
    /// sample when a pressure conversion completed this call, `None` when still converting
    /// or when it was a temperature conversion.
    pub fn poll(&mut self, now_s: f64) -> Result<Option<PressureSample>, Ms5837Error> {
        if self.prom.is_none() {
            return Err(Ms5837Error::NotInitialised {
                model: self.model.name(),
            });
        }
        let mut fresh = None;
        if let Some((which, ready)) = self.running {
            if now_s < ready {
                return Ok(None);
            }
            // Whatever happens next, this conversion is used up: a failed read restarts the
            // schedule on the next call instead of reading a stale ADC.
            self.running = None;
            let value = self.read_adc(which)?;
            match which {
                Conversion::D2 => {
                    self.d2 = Some(value);
                    self.d1_since_d2 = 0;
                }
                Conversion::D1 => {
                    self.d1_since_d2 += 1;
                    let d2 = self.d2.expect("a D1 is only started once a D2 exists");
                    let s = self.sample(value, d2)?;
                    self.latest = Some((s, now_s));
                    fresh = Some(s);
                }
            }
        }
        let next = if self.d2.is_none() || self.d1_since_d2 >= self.temperature_every {
            Conversion::D2
        } else {
            Conversion::D1
        };
        self.start(next, now_s)?;
        Ok(fresh)
    }

    /// The last good sample and when it was taken (s), if any.
    pub fn latest(&self) -> Option<(PressureSample, f64)> {
        self.latest
    }

    /// Give the bus back (tests use it to check the mock).
    pub fn release(self) -> I2C {
        self.i2c
    }
}

/// The MS5837 behind the flight software's [`PressureSensor`]: polls once per call and
/// returns the latest sample while it is younger than `max_age_s`.
pub struct DepthSensor<I2C, C> {
    /// The driver.
    pub sensor: Ms5837<I2C>,
    clock: C,
    max_age_s: f64,
}

impl<I2C: I2c, C: Clock> DepthSensor<I2C, C> {
    /// Wrap a driver; a sample older than `max_age_s` is reported as a fault, not reused.
    pub fn new(sensor: Ms5837<I2C>, clock: C, max_age_s: f64) -> Self {
        Self {
            sensor,
            clock,
            max_age_s,
        }
    }
}

impl<I2C: I2c, C: Clock> PressureSensor for DepthSensor<I2C, C> {
    fn read(&mut self) -> Result<PressureSample, DeviceError> {
        let now = self.clock.now_s();
        let name = Device::Pressure;
        self.sensor.poll(now).map_err(|e| match e {
            Ms5837Error::Bus { .. } => DeviceError::NoAnswer {
                device: name,
                detail: e.to_string(),
            },
            _ => DeviceError::BadData {
                device: name,
                detail: e.to_string(),
            },
        })?;
        match self.sensor.latest() {
            Some((s, t)) if now - t <= self.max_age_s => Ok(s),
            Some((_, t)) => Err(DeviceError::BadData {
                device: name,
                detail: format!("last sample is {:.2} s old", now - t),
            }),
            None => Err(DeviceError::BadData {
                device: name,
                detail: "no sample yet".into(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_hal::i2c::{ErrorKind, NoAcknowledgeSource};
    use embedded_hal_mock::eh1::delay::{CheckedDelay, NoopDelay, Transaction as D};
    use embedded_hal_mock::eh1::i2c::{Mock, Transaction as T};

    /// MS5837-30BA datasheet, "pressure and temperature calculation" example.
    const C30: [u16; 6] = [34982, 36352, 20328, 22354, 26646, 26146];
    const D1_30: u32 = 4958179;
    const D2_30: u32 = 6815414;
    /// MS5837-02BA datasheet, same table.
    const C02: [u16; 6] = [46372, 43981, 29059, 27842, 31553, 28165];
    const D1_02: u32 = 6465444;
    const D2_02: u32 = 8077636;

    fn prom(c: [u16; 6], version: u16) -> Prom {
        let mut words = [0u16; 7];
        words[0] = version << 5;
        words[1..].copy_from_slice(&c);
        let crc = Prom { words }.computed_crc();
        words[0] |= u16::from(crc) << 12;
        Prom { words }
    }

    #[test]
    fn crc4_reproduces_the_an520_example() {
        // AN520 (MEAS, C-code example for MS56xx/57xx/58xx): these eight words give CRC 0xB.
        let w = [
            0x3132, 0x3334, 0x3536, 0x3738, 0x3940, 0x4142, 0x4344, 0x4500,
        ];
        assert_eq!(crc4(&w), 0xB);
    }

    #[test]
    fn crc4_catches_every_single_bit_error_in_the_coefficients() {
        let good = prom(C30, 0x1A);
        assert_eq!(good.stored_crc(), good.computed_crc());
        for word in 1..7 {
            for bit in 0..16 {
                let mut bad = good;
                bad.words[word] ^= 1 << bit;
                assert_ne!(
                    bad.stored_crc(),
                    bad.computed_crc(),
                    "word {word} bit {bit}"
                );
            }
        }
    }

    #[test]
    fn datasheet_example_30ba_first_order_exactly() {
        let c = compensate_first_order(Model::Ba30, &prom(C30, 0x1A), D1_30, D2_30);
        assert_eq!(c.dt, -5962);
        assert_eq!(c.temp, 1981); // 19.81 °C
        assert_eq!(c.sens, 1145816755);
        // The datasheet prints OFF = 2381326464, which its own formula does not give:
        // C2·2¹⁶ + (C4·dT)/2⁷ = 2382364672 − 1041208 = 2381323464. P is the same either way
        // (the 3000 difference is under one 2¹³ step), so its P = 39998 cannot tell them apart.
        assert_eq!(c.off, 2381323464);
        assert_eq!(c.p, 39998); // 3999.8 mbar
    }

    #[test]
    fn datasheet_example_02ba_first_order_exactly() {
        let c = compensate_first_order(Model::Ba02, &prom(C02, 0x00), D1_02, D2_02);
        assert_eq!(c.dt, 68);
        assert_eq!(c.temp, 2000); // 20.00 °C
        assert_eq!(c.off, 5764707214);
        assert_eq!(c.sens, 3039050829);
        assert_eq!(c.p, 110002); // 1100.02 mbar
    }

    #[test]
    fn second_order_02ba_leaves_the_example_unchanged_at_20_degrees() {
        // TEMP = 2000 is not "< 20 °C": the 02BA has no high-temperature correction.
        let p = prom(C02, 0x00);
        assert_eq!(
            compensate(Model::Ba02, &p, D1_02, D2_02),
            compensate_first_order(Model::Ba02, &p, D1_02, D2_02)
        );
    }

    #[test]
    fn second_order_30ba_low_temperature_terms() {
        // TEMP = 1981 < 2000: Ti = 3·dT²/2³³ = 3·35544444/2³³ = 0, OFFi = 3·19²/2 = 541,
        // SENSi = 5·19²/8 = 225; P = ((D1·SENS2)/2²¹ − OFF2)/2¹³, worked by hand below.
        let c = compensate(Model::Ba30, &prom(C30, 0x1A), D1_30, D2_30);
        assert_eq!(c.temp, 1981);
        assert_eq!(c.off, 2381323464 - 541);
        assert_eq!(c.sens, 1145816755 - 225);
        let expected = ((i64::from(D1_30) * (1145816755 - 225)) >> 21) - (2381323464 - 541);
        assert_eq!(c.p, expected >> 13);
        assert_eq!(c.p, 39998); // a 0.03 mbar correction, under one count here
    }

    #[test]
    fn second_order_30ba_branches_move_temperature_the_right_way() {
        let p = prom(C30, 0x1A);
        // Hot (dT > 0, TEMP ≥ 20 °C): Ti = 2·dT²/2³⁷ lowers the temperature.
        let hot_d2 = 26646 * 256 + 1_000_000; // 51.16 °C
        let first = compensate_first_order(Model::Ba30, &p, D1_30, hot_d2);
        let second = compensate(Model::Ba30, &p, D1_30, hot_d2);
        assert!(first.temp > 2000);
        let dt = first.dt;
        assert_eq!(first.temp - second.temp, (2 * dt * dt) >> 37);
        // Very cold (TEMP < −15 °C) adds the 7·(TEMP+1500)² offset term.
        let cold_d2 = 26646 * 256 - 1_500_000; // −26.75 °C
        let f = compensate_first_order(Model::Ba30, &p, D1_30, cold_d2);
        let s = compensate(Model::Ba30, &p, D1_30, cold_d2);
        assert!(f.temp < -1500, "{}", f.temp);
        let t20 = (f.temp - 2000).pow(2);
        let t15 = (f.temp + 1500).pow(2);
        assert_eq!(f.off - s.off, ((3 * t20) >> 1) + 7 * t15);
        assert_eq!(f.sens - s.sens, ((5 * t20) >> 3) + 4 * t15);
    }

    fn init_script(p: &Prom) -> Vec<T> {
        let mut t = vec![T::write(ADDRESS, vec![CMD_RESET])];
        for (i, w) in p.words.iter().enumerate() {
            t.push(T::write(ADDRESS, vec![CMD_PROM_READ + 2 * i as u8]));
            t.push(T::read(ADDRESS, w.to_be_bytes().to_vec()));
        }
        t
    }

    fn adc(v: u32) -> [T; 2] {
        [
            T::write(ADDRESS, vec![CMD_ADC_READ]),
            T::read(ADDRESS, v.to_be_bytes()[1..].to_vec()),
        ]
    }

    #[test]
    fn init_and_blocking_measurement_wait_the_osr_time() {
        let p = prom(C30, 0x1A);
        let mut script = init_script(&p);
        script.push(T::write(ADDRESS, vec![0x4A])); // D1, OSR 8192
        script.extend(adc(D1_30));
        script.push(T::write(ADDRESS, vec![0x5A])); // D2, OSR 8192
        script.extend(adc(D2_30));
        let mut delay = CheckedDelay::new(&[
            D::delay_ms(RESET_WAIT_MS),
            D::delay_us(18_080),
            D::delay_us(18_080),
        ]);
        let mut s = Ms5837::new(Mock::new(&script), Model::Ba30, Osr::Osr8192, 10);
        assert_eq!(s.init(&mut delay).unwrap(), p);
        let sample = s.measure_blocking(&mut delay, 0.0).unwrap();
        // Second order on the datasheet example: still 39998 × 0.1 mbar.
        assert_eq!(sample.pressure_pa, 399_980.0);
        assert_eq!(sample.temperature_c, 19.81);
        delay.done();
        s.release().done();
    }

    #[test]
    fn missing_device_is_a_nack_on_the_reset() {
        let script = [T::write(ADDRESS, vec![CMD_RESET])
            .with_error(ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address))];
        let mut s = Ms5837::new(Mock::new(&script), Model::Ba30, Osr::Osr8192, 10);
        let e = s.init(&mut NoopDelay).unwrap_err();
        assert_eq!(
            e,
            Ms5837Error::Bus {
                model: "MS5837-30BA",
                address: 0x76,
                error: BusError::NotFound
            }
        );
        assert!(e.to_string().contains("missing"), "{e}");
        s.release().done();
    }

    #[test]
    fn corrupt_prom_is_refused() {
        let mut p = prom(C30, 0x1A);
        p.words[3] ^= 0x0100;
        let mut s = Ms5837::new(Mock::new(&init_script(&p)), Model::Ba30, Osr::Osr8192, 10);
        assert!(matches!(
            s.init(&mut NoopDelay),
            Err(Ms5837Error::Crc { .. })
        ));
        // And a refused PROM is not used: no sample without init.
        assert!(matches!(
            s.sample(D1_30, D2_30),
            Err(Ms5837Error::NotInitialised { .. })
        ));
        s.release().done();
    }

    #[test]
    fn zero_adc_and_out_of_range_are_errors() {
        let p = prom(C30, 0x1A);
        let mut script = init_script(&p);
        script.push(T::write(ADDRESS, vec![0x4A]));
        script.extend(adc(0));
        let mut s = Ms5837::new(Mock::new(&script), Model::Ba30, Osr::Osr8192, 10);
        s.init(&mut NoopDelay).unwrap();
        assert!(matches!(
            s.measure_blocking(&mut NoopDelay, 0.0),
            Err(Ms5837Error::AdcZero { which: "D1", .. })
        ));
        // A D1 at full scale gives more than 30 bar with these coefficients.
        let e = s.sample(0xFF_FFFF, D2_30).unwrap_err();
        assert!(
            matches!(
                e,
                Ms5837Error::OutOfRange {
                    what: "pressure",
                    ..
                }
            ),
            "{e}"
        );
        // A D2 far below C5·2⁸ is below −40 °C.
        let e = s.sample(D1_30, 1).unwrap_err();
        assert!(
            matches!(
                e,
                Ms5837Error::OutOfRange {
                    what: "temperature",
                    ..
                }
            ),
            "{e}"
        );
        s.release().done();
    }

    #[test]
    fn poll_never_reads_before_the_conversion_time_and_interleaves_temperature() {
        let p = prom(C30, 0x1A);
        let mut script = init_script(&p);
        // t = 0: nothing running → start D2.
        script.push(T::write(ADDRESS, vec![0x5A]));
        // t = 0.010: not ready (18.08 ms) → no bus traffic at all.
        // t = 0.020: read D2, start D1.
        script.extend(adc(D2_30));
        script.push(T::write(ADDRESS, vec![0x4A]));
        // t = 0.040: read D1 → sample; one D1 since D2 < 2 → start D1 again.
        script.extend(adc(D1_30));
        script.push(T::write(ADDRESS, vec![0x4A]));
        // t = 0.060: read D1 → sample; two D1 since D2 → start D2.
        script.extend(adc(D1_30));
        script.push(T::write(ADDRESS, vec![0x5A]));
        let mut s = Ms5837::new(Mock::new(&script), Model::Ba30, Osr::Osr8192, 2);
        s.init(&mut NoopDelay).unwrap();
        assert_eq!(s.poll(0.0).unwrap(), None);
        assert_eq!(s.poll(0.010).unwrap(), None);
        assert_eq!(s.poll(0.020).unwrap(), None);
        let a = s.poll(0.040).unwrap().expect("a pressure sample");
        assert_eq!(a.pressure_pa, 399_980.0);
        assert!(s.poll(0.060).unwrap().is_some());
        assert_eq!(s.latest().unwrap().1, 0.060);
        s.release().done();
    }

    #[test]
    fn depth_sensor_reports_stale_and_bus_faults() {
        use std::cell::Cell;
        use std::rc::Rc;
        #[derive(Clone)]
        struct Fake(Rc<Cell<f64>>);
        impl Clock for Fake {
            fn now_s(&self) -> f64 {
                self.0.get()
            }
        }
        let p = prom(C30, 0x1A);
        let mut script = init_script(&p);
        script.push(T::write(ADDRESS, vec![0x4A]));
        script.extend(adc(D1_30));
        script.push(T::write(ADDRESS, vec![0x5A]));
        script.extend(adc(D2_30));
        // Flight: t = 0 starts D1; t = 1.0 reads it (sample at 1.0) and starts D1.
        script.push(T::write(ADDRESS, vec![0x4A]));
        script.extend(adc(D1_30));
        script.push(T::write(ADDRESS, vec![0x4A]));
        // t = 2.0: the ADC read is NACKed (cable pulled).
        script.push(
            T::write(ADDRESS, vec![CMD_ADC_READ])
                .with_error(ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address)),
        );
        // t = 2.1: back; the schedule restarts with a D1, but the last sample (1.0) is stale.
        script.push(T::write(ADDRESS, vec![0x4A]));
        let t = Fake(Rc::new(Cell::new(0.0)));
        let mut s = Ms5837::new(Mock::new(&script), Model::Ba30, Osr::Osr8192, 10);
        s.init(&mut NoopDelay).unwrap();
        s.measure_blocking(&mut NoopDelay, 0.0).unwrap();
        let mut d = DepthSensor::new(s, t.clone(), 0.5);
        // The start-up sample serves the first cycle.
        assert_eq!(d.read().unwrap().pressure_pa, 399_980.0);
        t.0.set(1.0);
        assert_eq!(d.read().unwrap().pressure_pa, 399_980.0);
        assert_eq!(d.sensor.latest().unwrap().1, 1.0);
        t.0.set(2.0);
        assert!(matches!(d.read(), Err(DeviceError::NoAnswer { .. })));
        t.0.set(2.1);
        match d.read() {
            Err(DeviceError::BadData { detail, .. }) => {
                assert!(detail.contains("1.10 s old"), "{detail}")
            }
            other => panic!("{other:?}"),
        }
        d.sensor.release().done();
    }
}
