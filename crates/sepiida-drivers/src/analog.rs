//! ADS1115 16-bit ADC (the Pi has no analog inputs) and the battery monitor on one of its
//! channels.
//!
//! One ADC serves several readers (battery, actuator potentiometer) but converts one channel
//! at a time, so a [`AdcScanner`] owns it and converts the channels in turn, single-shot at
//! 860 SPS (1.2 ms): each [`poll`](AdcScanner::poll) checks the OS bit, and when the last
//! conversion is done stores it and starts the next channel. No call waits. The readers share
//! the scanner through [`SharedAdc`] (single-threaded flight loop, hence `Rc<RefCell>`).

use crate::bus::BusError;
use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;
use sepiida_fsw::hal::{Battery, Device, DeviceError};
use std::cell::RefCell;
use std::rc::Rc;
use thiserror::Error;

const REG_CONVERSION: u8 = 0x00;
const REG_CONFIG: u8 = 0x01;
/// OS = 1 (start), MODE = single-shot, DR = 860 SPS, comparator off.
const CONFIG_BASE: u16 = 0x8000 | 0x0100 | (0b111 << 5) | 0b11;
/// Datasheet conversion time at 860 SPS is 1/860 s; 2 ms for blocking reads.
const BLOCKING_WAIT_US: u32 = 2_000;
/// A conversion still busy after this many polls means the ADC is stuck.
const STUCK_POLLS: u32 = 10;

/// ADS1115 full-scale ranges (PGA setting, ± volts).
pub const FULL_SCALES_V: [f64; 6] = [6.144, 4.096, 2.048, 1.024, 0.512, 0.256];

/// Why a voltage could not be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AdcError {
    /// The I2C transfer failed.
    #[error("ADS1115 at 0x{address:02X}: {error}")]
    Bus {
        /// Its address.
        address: u8,
        /// What the bus said.
        error: BusError,
    },
    /// The conversion never finished.
    #[error("ADS1115 at 0x{address:02X}: conversion stuck")]
    Stuck {
        /// Its address.
        address: u8,
    },
    /// The channel was never converted (not in the scan list, or nothing done yet).
    #[error("ADS1115 AIN{channel}: no conversion yet")]
    NoValue {
        /// Channel.
        channel: u8,
    },
}

impl AdcError {
    fn to_device(&self, device: Device) -> DeviceError {
        match self {
            AdcError::Bus { .. } => DeviceError::NoAnswer {
                device,
                detail: self.to_string(),
            },
            _ => DeviceError::BadData {
                device,
                detail: self.to_string(),
            },
        }
    }
}

/// An ADS1115 converting a list of single-ended channels in turn.
pub struct AdcScanner<I2C> {
    i2c: I2C,
    address: u8,
    pga_bits: u16,
    full_scale_v: f64,
    channels: Vec<u8>,
    next: usize,
    running: Option<u8>,
    busy_polls: u32,
    values: [Option<f64>; 4],
}

/// The scanner shared by its readers.
pub type SharedAdc<I2C> = Rc<RefCell<AdcScanner<I2C>>>;

impl<I2C: I2c> AdcScanner<I2C> {
    /// A scanner of `channels` (0–3, AINx against GND) at ±`full_scale_v` (one of
    /// [`FULL_SCALES_V`]; other values take the next larger range).
    pub fn new(i2c: I2C, address: u8, full_scale_v: f64, channels: Vec<u8>) -> Self {
        let idx = FULL_SCALES_V
            .iter()
            .rposition(|&fs| fs >= full_scale_v)
            .unwrap_or(0);
        Self {
            i2c,
            address,
            pga_bits: idx as u16,
            full_scale_v: FULL_SCALES_V[idx],
            channels,
            next: 0,
            running: None,
            busy_polls: 0,
            values: [None; 4],
        }
    }

    /// Share it between readers.
    pub fn shared(self) -> SharedAdc<I2C> {
        Rc::new(RefCell::new(self))
    }

    fn bus(&self, e: impl embedded_hal::i2c::Error) -> AdcError {
        AdcError::Bus {
            address: self.address,
            error: BusError::from_hal(e),
        }
    }

    fn config(&self, channel: u8) -> u16 {
        CONFIG_BASE | ((0b100 | u16::from(channel & 3)) << 12) | (self.pga_bits << 9)
    }

    fn start(&mut self, channel: u8) -> Result<(), AdcError> {
        let [hi, lo] = self.config(channel).to_be_bytes();
        self.i2c
            .write(self.address, &[REG_CONFIG, hi, lo])
            .map_err(|e| self.bus(e))?;
        self.running = Some(channel);
        self.busy_polls = 0;
        Ok(())
    }

    fn busy(&mut self) -> Result<bool, AdcError> {
        let mut b = [0u8; 2];
        self.i2c
            .write_read(self.address, &[REG_CONFIG], &mut b)
            .map_err(|e| self.bus(e))?;
        // OS reads 0 while converting.
        Ok(b[0] & 0x80 == 0)
    }

    fn read_result(&mut self) -> Result<f64, AdcError> {
        let mut b = [0u8; 2];
        self.i2c
            .write_read(self.address, &[REG_CONVERSION], &mut b)
            .map_err(|e| self.bus(e))?;
        Ok(f64::from(i16::from_be_bytes(b)) * self.full_scale_v / 32768.0)
    }

    /// Advance the scan without waiting.
    pub fn poll(&mut self) -> Result<(), AdcError> {
        if let Some(ch) = self.running {
            if self.busy()? {
                self.busy_polls += 1;
                if self.busy_polls > STUCK_POLLS {
                    self.running = None;
                    return Err(AdcError::Stuck {
                        address: self.address,
                    });
                }
                return Ok(());
            }
            self.running = None;
            self.values[usize::from(ch)] = Some(self.read_result()?);
        }
        if let Some(&ch) = self.channels.get(self.next) {
            self.next = (self.next + 1) % self.channels.len();
            self.start(ch)?;
        }
        Ok(())
    }

    /// Convert every channel, waiting for each (start-up and self-test).
    pub fn measure_all_blocking(&mut self, delay: &mut impl DelayNs) -> Result<(), AdcError> {
        self.running = None;
        for ch in self.channels.clone() {
            self.start(ch)?;
            delay.delay_us(BLOCKING_WAIT_US);
            if self.busy()? {
                return Err(AdcError::Stuck {
                    address: self.address,
                });
            }
            self.running = None;
            self.values[usize::from(ch)] = Some(self.read_result()?);
        }
        Ok(())
    }

    /// The latest voltage on `channel` (V at the ADC pin).
    pub fn volts(&self, channel: u8) -> Result<f64, AdcError> {
        self.values
            .get(usize::from(channel))
            .copied()
            .flatten()
            .ok_or(AdcError::NoValue { channel })
    }

    /// Give the bus back.
    pub fn release(self) -> I2C {
        self.i2c
    }
}

/// Pack voltage through a resistive divider into an ADC channel.
pub struct BatteryMonitor<I2C> {
    adc: SharedAdc<I2C>,
    channel: u8,
    divider_ratio: f64,
}

impl<I2C: I2c> BatteryMonitor<I2C> {
    /// `divider_ratio` = (R_top + R_bottom) / R_bottom: pack volts per ADC volt.
    pub fn new(adc: SharedAdc<I2C>, channel: u8, divider_ratio: f64) -> Self {
        Self {
            adc,
            channel,
            divider_ratio,
        }
    }

    /// The latest pack voltage without polling the ADC (self-test after a blocking scan).
    pub fn latest_v(&self) -> Result<f64, AdcError> {
        Ok(self.adc.borrow().volts(self.channel)? * self.divider_ratio)
    }
}

impl<I2C: I2c> Battery for BatteryMonitor<I2C> {
    fn voltage(&mut self) -> Result<f64, DeviceError> {
        let mut adc = self.adc.borrow_mut();
        adc.poll().map_err(|e| e.to_device(Device::Battery))?;
        let v = adc
            .volts(self.channel)
            .map_err(|e| e.to_device(Device::Battery))?;
        Ok(v * self.divider_ratio)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_hal::i2c::{ErrorKind, NoAcknowledgeSource};
    use embedded_hal_mock::eh1::delay::NoopDelay;
    use embedded_hal_mock::eh1::i2c::{Mock, Transaction as T};

    const A: u8 = 0x48;

    #[test]
    // Grouped by register field (OS, MUX, PGA, MODE, DR, COMP_*) to read against the datasheet.
    #[allow(clippy::unusual_byte_groupings)]
    fn config_word_matches_the_datasheet_layout() {
        let s = AdcScanner::new(Mock::new(&[]), A, 4.096, vec![0]);
        // OS 1 | MUX 100 (AIN0–GND) | PGA 001 (±4.096) | MODE 1 | DR 111 | COMP_QUE 11.
        assert_eq!(s.config(0), 0b1_100_001_1_111_0_0_0_11);
        assert_eq!(s.config(3), 0b1_111_001_1_111_0_0_0_11);
        s.release().done();
    }

    #[test]
    fn scans_channels_in_turn_without_waiting() {
        let c0 = 0xC3E3u16.to_be_bytes().to_vec(); // AIN0, ±4.096
        let c1 = 0xD3E3u16.to_be_bytes().to_vec(); // AIN1
        let script = [
            T::write(A, [vec![0x01], c0].concat()),
            // Busy (OS = 0): nothing else this poll.
            T::write_read(A, vec![0x01], vec![0x43, 0xE3]),
            // Done: read 16384 counts = 2.048 V, start AIN1.
            T::write_read(A, vec![0x01], vec![0xC3, 0xE3]),
            T::write_read(A, vec![0x00], vec![0x40, 0x00]),
            T::write(A, [vec![0x01], c1].concat()),
            // Done: −1 count on AIN1, back to AIN0.
            T::write_read(A, vec![0x01], vec![0xD3, 0xE3]),
            T::write_read(A, vec![0x00], vec![0xFF, 0xFF]),
            T::write(A, vec![0x01, 0xC3, 0xE3]),
        ];
        let adc = AdcScanner::new(Mock::new(&script), A, 4.096, vec![0, 1]).shared();
        let mut bat = BatteryMonitor::new(adc.clone(), 0, 4.0);
        assert!(matches!(bat.voltage(), Err(DeviceError::BadData { .. })));
        assert!(bat.voltage().is_err()); // still busy, still nothing
        assert_eq!(bat.voltage().unwrap(), 2.048 * 4.0);
        adc.borrow_mut().poll().unwrap();
        assert_eq!(adc.borrow().volts(1).unwrap(), -4.096 / 32768.0);
        drop(bat);
        Rc::try_unwrap(adc)
            .ok()
            .unwrap()
            .into_inner()
            .release()
            .done();
    }

    #[test]
    fn missing_adc_is_no_answer_and_stuck_is_reported() {
        let nack = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);
        let script = [T::write(A, vec![0x01, 0xC3, 0xE3]).with_error(nack)];
        let adc = AdcScanner::new(Mock::new(&script), A, 4.096, vec![0]).shared();
        let mut bat = BatteryMonitor::new(adc.clone(), 0, 4.0);
        match bat.voltage() {
            Err(DeviceError::NoAnswer { detail, .. }) => assert!(detail.contains("missing")),
            other => panic!("{other:?}"),
        }
        drop(bat);
        Rc::try_unwrap(adc)
            .ok()
            .unwrap()
            .into_inner()
            .release()
            .done();

        let script = [
            T::write(A, vec![0x01, 0xC3, 0xE3]),
            T::write_read(A, vec![0x01], vec![0x43, 0xE3]),
        ];
        let mut s = AdcScanner::new(Mock::new(&script), A, 4.096, vec![0]);
        assert!(matches!(
            s.measure_all_blocking(&mut NoopDelay),
            Err(AdcError::Stuck { .. })
        ));
        s.release().done();
    }
}
