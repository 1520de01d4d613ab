//! LSM6DSOX 6-axis IMU (ST), register-level over I2C.
//!
//! Why this part rather than the BNO055 the paper era used: the Pi's I2C controller corrupts
//! transfers with devices that stretch the clock, and the BNO055 does (docs/deployment.md, "I2C clock stretching");
//! the LSM6DSOX never stretches, so it runs on the hardware I2C bus at 400 kHz. It has no
//! on-chip fusion, which we do not need: the flight software's own pitch estimator takes
//! accelerometer x/z and gyro y. It is on common breakout boards (Adafruit 4438, SparkFun)
//! at 3.3 V. One 12-byte burst read per cycle gives gyro and accelerometer from the same
//! output sample (block data update on).

use crate::bus::BusError;
use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;
use sepiida_fsw::hal::{Device, DeviceError, Imu, ImuSample};
use thiserror::Error;

/// WHO_AM_I of the LSM6DSOX.
pub const WHO_AM_I_VALUE: u8 = 0x6C;
const REG_WHO_AM_I: u8 = 0x0F;
const REG_CTRL1_XL: u8 = 0x10;
const REG_CTRL2_G: u8 = 0x11;
const REG_CTRL3_C: u8 = 0x12;
const REG_CTRL9_XL: u8 = 0x18;
const REG_STATUS: u8 = 0x1E;
const REG_OUTX_L_G: u8 = 0x22;
/// CTRL3_C: SW_RESET (self-clearing once the reset is done).
const CTRL3_SW_RESET: u8 = 0x01;
/// CTRL3_C: BDU (no torn high/low bytes) | IF_INC (burst reads), the rest default.
const CTRL3_RUN: u8 = 0x44;
/// CTRL9_XL: I3C_disable. The part starts with its I3C interface on, which can take SDA
/// activity for I3C traffic; on a plain I2C bus ST's start-up turns it off.
const CTRL9_I3C_DISABLE: u8 = 0x02;
/// STATUS_REG: XLDA (accelerometer data ready) | GDA (gyro data ready).
const STATUS_XLDA_GDA: u8 = 0x03;
/// Polls of SW_RESET, 100 µs apart: the reset takes ~50 µs (datasheet), 10 ms is generous.
const RESET_POLLS: u32 = 100;
/// Polls of STATUS_REG, 1 ms apart, for the first sample after the ODR is set: 1/ODR plus
/// the turn-on time (tens of ms for the gyro at 104 Hz); 250 ms bounds it.
const DATA_READY_POLLS: u32 = 250;
/// Standard gravity (m/s²) for g → m/s².
pub const G: f64 = 9.80665;

/// A body axis as a signed sensor axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AxisMap {
    /// Sensor axis index: 0 = X, 1 = Y, 2 = Z.
    pub axis: usize,
    /// +1 or −1.
    pub sign: i8,
}

impl AxisMap {
    /// From "+x", "-z", ….
    pub fn parse(s: &str) -> Option<AxisMap> {
        let (sign, rest) = match s.as_bytes().first()? {
            b'+' => (1, &s[1..]),
            b'-' => (-1, &s[1..]),
            _ => return None,
        };
        let axis = match rest {
            "x" | "X" => 0,
            "y" | "Y" => 1,
            "z" | "Z" => 2,
            _ => return None,
        };
        Some(AxisMap { axis, sign })
    }

    fn unit(self) -> [i32; 3] {
        let mut u = [0; 3];
        u[self.axis] = i32::from(self.sign);
        u
    }

    fn from_unit(u: [i32; 3]) -> AxisMap {
        let axis = u.iter().position(|&c| c != 0).expect("a unit vector");
        AxisMap {
            axis,
            sign: u[axis].signum() as i8,
        }
    }

    fn pick(self, v: [f64; 3]) -> f64 {
        f64::from(self.sign) * v[self.axis]
    }
}

/// How the sensor sits in the hull: body x (forward) and z (down) as sensor axes; body y
/// follows as z × x (right-handed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mounting {
    /// x_B.
    pub x: AxisMap,
    /// y_B = z_B × x_B.
    pub y: AxisMap,
    /// z_B.
    pub z: AxisMap,
}

impl Mounting {
    /// From body x and z; `None` if they are the same sensor axis.
    pub fn new(x: AxisMap, z: AxisMap) -> Option<Mounting> {
        if x.axis == z.axis {
            return None;
        }
        let (a, b) = (z.unit(), x.unit());
        let y = [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ];
        Some(Mounting {
            x,
            y: AxisMap::from_unit(y),
            z,
        })
    }

    fn body_from_sensor(&self, v: [f64; 3]) -> [f64; 3] {
        [self.x.pick(v), self.y.pick(v), self.z.pick(v)]
    }
}

/// Full-scale and output data rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSettings {
    /// Accelerometer range (±g): 2, 4, 8 or 16.
    pub accel_range_g: u32,
    /// Gyro range (±°/s): 125, 250, 500, 1000 or 2000.
    pub gyro_range_dps: u32,
    /// Output data rate (Hz): 52, 104, 208, 416 or 833 (at least the 50 Hz loop).
    pub odr_hz: u32,
    /// Axis mapping.
    pub mounting: Mounting,
}

impl ImuSettings {
    /// CTRL1_XL FS_XL bits and sensitivity (g/LSB), datasheet table 2.
    pub fn accel_code(range_g: u32) -> Option<(u8, f64)> {
        Some(match range_g {
            2 => (0b00, 0.061e-3),
            4 => (0b10, 0.122e-3),
            8 => (0b11, 0.244e-3),
            16 => (0b01, 0.488e-3),
            _ => return None,
        })
    }

    /// CTRL2_G low nibble (FS_G in bits 3:2, FS_125 in bit 1) and sensitivity (°/s per LSB).
    pub fn gyro_code(range_dps: u32) -> Option<(u8, f64)> {
        Some(match range_dps {
            125 => (0b0010, 4.375e-3),
            250 => (0b0000, 8.75e-3),
            500 => (0b0100, 17.5e-3),
            1000 => (0b1000, 35e-3),
            2000 => (0b1100, 70e-3),
            _ => return None,
        })
    }

    /// ODR bits (the same code for accelerometer and gyro).
    pub fn odr_code(odr_hz: u32) -> Option<u8> {
        Some(match odr_hz {
            52 => 0b0011,
            104 => 0b0100,
            208 => 0b0101,
            416 => 0b0110,
            833 => 0b0111,
            _ => return None,
        })
    }
}

/// Why the IMU gave no sample.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ImuError {
    /// The I2C transfer failed.
    #[error("LSM6DSOX at 0x{address:02X}: {error}")]
    Bus {
        /// Its address.
        address: u8,
        /// What the bus said.
        error: BusError,
    },
    /// Something answered but it is not an LSM6DSOX.
    #[error(
        "LSM6DSOX at 0x{address:02X}: WHO_AM_I = 0x{found:02X}, expected 0x6C (another part at this address?)"
    )]
    WrongId {
        /// Its address.
        address: u8,
        /// What WHO_AM_I read.
        found: u8,
    },
    /// A used axis sits at the end of its range: the true value is unknown.
    #[error("LSM6DSOX: {what} saturated at its ±{range} range")]
    Saturated {
        /// "accelerometer" or "gyro".
        what: &'static str,
        /// The range, with unit.
        range: String,
    },
    /// Settings not in the part's tables.
    #[error("LSM6DSOX: unsupported setting {0}")]
    Setting(String),
    /// Not configured yet.
    #[error("LSM6DSOX: not initialised")]
    NotInitialised,
    /// A start-up step did not finish in its time.
    #[error("LSM6DSOX at 0x{address:02X}: {what} after {waited_ms} ms")]
    Timeout {
        /// Its address.
        address: u8,
        /// What did not happen.
        what: &'static str,
        /// How long it was given (ms).
        waited_ms: u32,
    },
}

/// One three-axis reading in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuReading {
    /// Specific force (m/s²), body x, y, z.
    pub accel_m_s2: [f64; 3],
    /// Angular rate (rad/s), body x, y, z.
    pub gyro_rad_s: [f64; 3],
}

/// An LSM6DSOX on an I2C bus.
pub struct Lsm6dsox<I2C> {
    i2c: I2C,
    address: u8,
    settings: ImuSettings,
    scale: Option<(f64, f64)>,
}

impl<I2C: I2c> Lsm6dsox<I2C> {
    /// A driver at `address` (0x6A with SDO low, 0x6B high). Nothing is sent until
    /// [`init`](Self::init).
    pub fn new(i2c: I2C, address: u8, settings: ImuSettings) -> Self {
        Self {
            i2c,
            address,
            settings,
            scale: None,
        }
    }

    /// Its address.
    pub fn address(&self) -> u8 {
        self.address
    }

    fn bus(&self, e: impl embedded_hal::i2c::Error) -> ImuError {
        ImuError::Bus {
            address: self.address,
            error: BusError::from_hal(e),
        }
    }

    fn write_reg(&mut self, reg: u8, value: u8) -> Result<(), ImuError> {
        self.i2c
            .write(self.address, &[reg, value])
            .map_err(|e| self.bus(e))
    }

    fn read_reg(&mut self, reg: u8) -> Result<u8, ImuError> {
        let mut v = [0u8];
        self.i2c
            .write_read(self.address, &[reg], &mut v)
            .map_err(|e| self.bus(e))?;
        Ok(v[0])
    }

    /// Poll `reg` every `every_us` until `done(value)`, at most `polls` times.
    fn poll(
        &mut self,
        delay: &mut impl DelayNs,
        reg: u8,
        done: impl Fn(u8) -> bool,
        every_us: u32,
        polls: u32,
        what: &'static str,
    ) -> Result<(), ImuError> {
        for _ in 0..polls {
            if done(self.read_reg(reg)?) {
                return Ok(());
            }
            delay.delay_us(every_us);
        }
        if done(self.read_reg(reg)?) {
            return Ok(());
        }
        Err(ImuError::Timeout {
            address: self.address,
            what,
            waited_ms: every_us * polls / 1000,
        })
    }

    /// ST's start-up sequence (the LSM6DSOX reference driver's read-data-polling example):
    /// check WHO_AM_I; SW_RESET and poll until it clears; disable I3C; block data update;
    /// full scales and output data rates; then wait (bounded) for STATUS_REG to say both the
    /// accelerometer and the gyro have a sample, so that the first read is a real one.
    pub fn init(&mut self, delay: &mut impl DelayNs) -> Result<(), ImuError> {
        self.scale = None;
        let id = self.read_reg(REG_WHO_AM_I)?;
        if id != WHO_AM_I_VALUE {
            return Err(ImuError::WrongId {
                address: self.address,
                found: id,
            });
        }
        let s = self.settings;
        let (fs_xl, acc_lsb) = ImuSettings::accel_code(s.accel_range_g)
            .ok_or_else(|| ImuError::Setting(format!("accel ±{} g", s.accel_range_g)))?;
        let (fs_g, gyro_lsb) = ImuSettings::gyro_code(s.gyro_range_dps)
            .ok_or_else(|| ImuError::Setting(format!("gyro ±{} °/s", s.gyro_range_dps)))?;
        let odr = ImuSettings::odr_code(s.odr_hz)
            .ok_or_else(|| ImuError::Setting(format!("ODR {} Hz", s.odr_hz)))?;
        // A reset puts every register at its default whatever a previous run left; the bit
        // clears itself when the reset is done, and nothing written before then sticks.
        self.write_reg(REG_CTRL3_C, CTRL3_SW_RESET)?;
        self.poll(
            delay,
            REG_CTRL3_C,
            |v| v & CTRL3_SW_RESET == 0,
            100,
            RESET_POLLS,
            "SW_RESET did not clear",
        )?;
        let ctrl9 = self.read_reg(REG_CTRL9_XL)?;
        self.write_reg(REG_CTRL9_XL, ctrl9 | CTRL9_I3C_DISABLE)?;
        self.write_reg(REG_CTRL3_C, CTRL3_RUN)?;
        self.write_reg(REG_CTRL1_XL, (odr << 4) | (fs_xl << 2))?;
        self.write_reg(REG_CTRL2_G, (odr << 4) | fs_g)?;
        self.poll(
            delay,
            REG_STATUS,
            |v| v & STATUS_XLDA_GDA == STATUS_XLDA_GDA,
            1000,
            DATA_READY_POLLS,
            "no accelerometer and gyro sample (STATUS_REG XLDA/GDA)",
        )?;
        self.scale = Some((acc_lsb * G, (gyro_lsb).to_radians()));
        Ok(())
    }

    /// One burst read of gyro and accelerometer, in the body frame.
    pub fn read_body(&mut self) -> Result<ImuReading, ImuError> {
        let (acc_scale, gyro_scale) = self.scale.ok_or(ImuError::NotInitialised)?;
        let mut buf = [0u8; 12];
        self.i2c
            .write_read(self.address, &[REG_OUTX_L_G], &mut buf)
            .map_err(|e| self.bus(e))?;
        let raw: [i16; 6] =
            std::array::from_fn(|i| i16::from_le_bytes([buf[2 * i], buf[2 * i + 1]]));
        let saturated = |r: &[i16]| r.iter().any(|&v| v == i16::MAX || v == i16::MIN);
        if saturated(&raw[3..]) {
            return Err(ImuError::Saturated {
                what: "accelerometer",
                range: format!("{} g", self.settings.accel_range_g),
            });
        }
        if saturated(&raw[..3]) {
            return Err(ImuError::Saturated {
                what: "gyro",
                range: format!("{} °/s", self.settings.gyro_range_dps),
            });
        }
        let gyro = [0, 1, 2].map(|i| f64::from(raw[i]) * gyro_scale);
        let accel = [3, 4, 5].map(|i| f64::from(raw[i]) * acc_scale);
        let m = &self.settings.mounting;
        Ok(ImuReading {
            accel_m_s2: m.body_from_sensor(accel),
            gyro_rad_s: m.body_from_sensor(gyro),
        })
    }

    /// Give the bus back.
    pub fn release(self) -> I2C {
        self.i2c
    }
}

impl<I2C: I2c> Imu for Lsm6dsox<I2C> {
    fn read(&mut self) -> Result<ImuSample, DeviceError> {
        let r = self.read_body().map_err(|e| match e {
            ImuError::Bus { .. } => DeviceError::NoAnswer {
                device: Device::Imu,
                detail: e.to_string(),
            },
            _ => DeviceError::BadData {
                device: Device::Imu,
                detail: e.to_string(),
            },
        })?;
        Ok(ImuSample {
            accel_m_s2: [r.accel_m_s2[0], r.accel_m_s2[2]],
            gyro_y_rad_s: r.gyro_rad_s[1],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_hal_mock::eh1::delay::NoopDelay;
    use embedded_hal_mock::eh1::i2c::{Mock, Transaction as T};

    const A: u8 = 0x6A;

    fn settings(x: &str, z: &str) -> ImuSettings {
        ImuSettings {
            accel_range_g: 4,
            gyro_range_dps: 250,
            odr_hz: 104,
            mounting: Mounting::new(AxisMap::parse(x).unwrap(), AxisMap::parse(z).unwrap())
                .unwrap(),
        }
    }

    fn init_script() -> Vec<T> {
        vec![
            T::write_read(A, vec![0x0F], vec![0x6C]),
            T::write(A, vec![0x12, 0x01]),
            // Still resetting, then done (IF_INC is the default).
            T::write_read(A, vec![0x12], vec![0x05]),
            T::write_read(A, vec![0x12], vec![0x04]),
            // I3C off: CTRL9_XL's default 0xE0 | I3C_disable.
            T::write_read(A, vec![0x18], vec![0xE0]),
            T::write(A, vec![0x18, 0xE2]),
            T::write(A, vec![0x12, 0x44]),
            // 104 Hz = 0100, ±4 g = 10 → 0100_1000.
            T::write(A, vec![0x10, 0x48]),
            // 104 Hz, ±250 °/s = 00 → 0100_0000.
            T::write(A, vec![0x11, 0x40]),
            // No sample yet, then the accelerometer only, then both.
            T::write_read(A, vec![0x1E], vec![0x00]),
            T::write_read(A, vec![0x1E], vec![0x01]),
            T::write_read(A, vec![0x1E], vec![0x03]),
        ]
    }

    fn out(gyro: [i16; 3], accel: [i16; 3]) -> T {
        let mut b = Vec::new();
        for v in gyro.iter().chain(accel.iter()) {
            b.extend_from_slice(&v.to_le_bytes());
        }
        T::write_read(A, vec![0x22], b)
    }

    #[test]
    fn body_y_is_z_cross_x() {
        // Sensor mounted upside down and backwards: x_B = −x, z_B = −z → y_B = +y.
        let m =
            Mounting::new(AxisMap::parse("-x").unwrap(), AxisMap::parse("-z").unwrap()).unwrap();
        assert_eq!(m.y, AxisMap { axis: 1, sign: 1 });
        // Standard: x_B = +x, z_B = +z → y_B = z × x = +y.
        let m =
            Mounting::new(AxisMap::parse("+x").unwrap(), AxisMap::parse("+z").unwrap()).unwrap();
        assert_eq!(m.y, AxisMap { axis: 1, sign: 1 });
        // x_B = +y, z_B = −z: (−z) × y = +x.
        let m =
            Mounting::new(AxisMap::parse("+y").unwrap(), AxisMap::parse("-z").unwrap()).unwrap();
        assert_eq!(m.y, AxisMap { axis: 0, sign: 1 });
        assert!(
            Mounting::new(AxisMap::parse("+x").unwrap(), AxisMap::parse("-x").unwrap()).is_none()
        );
    }

    #[test]
    fn level_at_rest_reads_minus_g_on_body_z() {
        // Chip face up (sensor z up), body z down: z_B = −z. At rest the accelerometer reads
        // +1 g on sensor z (8197 LSB at 0.122 mg/LSB), so body z reads −g.
        let mut script = init_script();
        script.push(out([0, 1000, 0], [0, 0, 8197]));
        let mut imu = Lsm6dsox::new(Mock::new(&script), A, settings("+x", "-z"));
        imu.init(&mut NoopDelay).unwrap();
        let s = imu.read().unwrap();
        assert!((s.accel_m_s2[1] + G).abs() < 0.01 * G, "{:?}", s);
        assert_eq!(s.accel_m_s2[0], 0.0);
        // z_B = −z, x_B = +x → y_B = −y: 1000 LSB × 8.75 m°/s = 8.75 °/s on sensor y.
        assert!((s.gyro_y_rad_s + 8.75f64.to_radians()).abs() < 1e-9);
        imu.release().done();
    }

    #[test]
    fn wrong_who_am_i_is_refused() {
        // 0x69 is the LSM6DS3's WHO_AM_I: a different part on the same address.
        let script = [T::write_read(A, vec![0x0F], vec![0x69])];
        let mut imu = Lsm6dsox::new(Mock::new(&script), A, settings("+x", "-z"));
        let e = imu.init(&mut NoopDelay).unwrap_err();
        assert_eq!(
            e,
            ImuError::WrongId {
                address: A,
                found: 0x69
            }
        );
        assert!(e.to_string().contains("0x69"));
        // Not configured: no reading.
        assert_eq!(imu.read_body().unwrap_err(), ImuError::NotInitialised);
        imu.release().done();
    }

    #[test]
    fn saturation_and_bus_errors_are_faults() {
        use embedded_hal::i2c::ErrorKind;
        let mut script = init_script();
        script.push(out([0, 0, 0], [i16::MAX, 0, 8197]));
        script.push(out([0, i16::MIN, 0], [0, 0, 8197]));
        script.push(T::write_read(A, vec![0x22], vec![0; 12]).with_error(ErrorKind::Bus));
        let mut imu = Lsm6dsox::new(Mock::new(&script), A, settings("+x", "-z"));
        imu.init(&mut NoopDelay).unwrap();
        assert!(matches!(
            imu.read_body(),
            Err(ImuError::Saturated {
                what: "accelerometer",
                ..
            })
        ));
        assert!(matches!(
            imu.read_body(),
            Err(ImuError::Saturated { what: "gyro", .. })
        ));
        assert!(matches!(imu.read(), Err(DeviceError::NoAnswer { .. })));
        imu.release().done();
    }
}
