//! Link quality: frames received and lost, judged from the vehicle's sequence numbers.

use std::collections::VecDeque;

use super::QUALITY_WINDOW_S;

/// Frames received and lost, per second, for the last [`QUALITY_WINDOW_S`].
#[derive(Default)]
pub(super) struct Quality {
    last_seq: Option<u8>,
    buckets: VecDeque<(i64, u64, u64)>,
}

impl Quality {
    pub(super) fn frame(&mut self, now_s: f64, seq: u8) {
        let lost = match self.last_seq {
            // A gap of more than half the sequence space is a restart or reordering, not
            // 200 lost frames.
            Some(last) => match seq.wrapping_sub(last.wrapping_add(1)) {
                g if g < 128 => g as u64,
                _ => 0,
            },
            None => 0,
        };
        self.last_seq = Some(seq);
        let second = now_s.floor() as i64;
        match self.buckets.back_mut() {
            Some(b) if b.0 == second => {
                b.1 += 1;
                b.2 += lost;
            }
            _ => self.buckets.push_back((second, 1, lost)),
        }
        self.trim(now_s);
    }

    fn trim(&mut self, now_s: f64) {
        let oldest = (now_s - QUALITY_WINDOW_S).floor() as i64;
        while self.buckets.front().is_some_and(|b| b.0 < oldest) {
            self.buckets.pop_front();
        }
    }

    /// (frames per second, loss in %).
    pub(super) fn judge(&mut self, now_s: f64) -> (f64, f64) {
        self.trim(now_s);
        let (got, lost) = self
            .buckets
            .iter()
            .fold((0, 0), |(g, l), b| (g + b.1, l + b.2));
        let loss = if got + lost == 0 {
            0.0
        } else {
            100.0 * lost as f64 / (got + lost) as f64
        };
        (got as f64 / QUALITY_WINDOW_S, loss)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sequence_gaps_count_as_loss() {
        let mut q = Quality::default();
        for (i, seq) in [0u8, 1, 2, 5, 6].into_iter().enumerate() {
            q.frame(100.0 + i as f64 * 0.1, seq);
        }
        let (fps, loss) = q.judge(100.5);
        // 5 received, 2 lost (3 and 4).
        assert!((loss - 100.0 * 2.0 / 7.0).abs() < 1e-9, "{loss}");
        assert!((fps - 0.5).abs() < 1e-9, "{fps}");
        // Wrapping is not loss; a big jump back (a restart) is not either.
        q.frame(100.6, 7);
        q.frame(100.7, 3);
        assert!((q.judge(100.8).1 - 100.0 * 2.0 / 9.0).abs() < 1e-9);
        // Old seconds fall out of the window.
        assert_eq!(q.judge(200.0), (0.0, 0.0));
    }
}
