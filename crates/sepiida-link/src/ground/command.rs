//! [`Command`]: COMMAND_LONG until its COMMAND_ACK.

use super::exchange::{Attempts, Due, Exchange, GcsError, Retry};
use super::{Inbox, Target};
use crate::mapping::GliderMode;
use mavlink::dialects::common::*;

/// COMMAND_LONG until its COMMAND_ACK (confirmation counts the retries).
#[derive(Debug, Clone)]
pub struct Command {
    target: Target,
    attempts: Attempts,
    command: MavCmd,
    params: [f32; 7],
    reason: Option<String>,
}

impl Command {
    /// Any command.
    pub fn new(target: Target, command: MavCmd, params: [f32; 7], retry: Retry) -> Self {
        Self {
            target,
            attempts: Attempts::new(retry),
            command,
            params,
            reason: None,
        }
    }

    /// Start the loaded mission (MAV_CMD_MISSION_START).
    pub fn start_mission(target: Target, retry: Retry) -> Self {
        Self::new(target, MavCmd::MAV_CMD_MISSION_START, [0.0; 7], retry)
    }

    /// Stop the mission and hold (MAV_CMD_DO_PAUSE_CONTINUE, param1 = 0).
    pub fn stop_mission(target: Target, retry: Retry) -> Self {
        Self::new(target, MavCmd::MAV_CMD_DO_PAUSE_CONTINUE, [0.0; 7], retry)
    }

    /// Abort: recovery to the surface (MAV_CMD_DO_FLIGHTTERMINATION, param1 = 1).
    pub fn abort(target: Target, retry: Retry) -> Self {
        let mut p = [0.0; 7];
        p[0] = 1.0;
        Self::new(target, MavCmd::MAV_CMD_DO_FLIGHTTERMINATION, p, retry)
    }

    /// Set the mode (MAV_CMD_DO_SET_MODE with custom mode).
    pub fn set_mode(target: Target, mode: GliderMode, retry: Retry) -> Self {
        let mut p = [0.0; 7];
        p[0] = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32;
        p[1] = mode.custom_mode() as f32;
        Self::new(target, MavCmd::MAV_CMD_DO_SET_MODE, p, retry)
    }
}

impl Exchange for Command {
    type Output = ();

    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<(), GcsError>> {
        if let Some(t) = inbox.latest_text_at_least(MavSeverity::MAV_SEVERITY_WARNING) {
            self.reason = Some(t.to_string());
        }
        for f in &inbox.frames {
            if let MavMessage::COMMAND_ACK(a) = &f.message
                && a.command == self.command
            {
                return match a.result {
                    MavResult::MAV_RESULT_ACCEPTED => Some(Ok(())),
                    MavResult::MAV_RESULT_IN_PROGRESS => {
                        self.attempts.progress();
                        self.attempts.sent_s = Some(now_s);
                        None
                    }
                    result => Some(Err(GcsError::CommandRefused {
                        what: format!("{:?}", self.command),
                        result,
                        reason: self.reason.clone(),
                    })),
                };
            }
        }
        match self.attempts.due(now_s) {
            Due::Wait => None,
            Due::GiveUp => Some(Err(self.attempts.no_answer(format!("{:?}", self.command)))),
            Due::Send => {
                let p = self.params;
                out.push(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                    param1: p[0],
                    param2: p[1],
                    param3: p[2],
                    param4: p[3],
                    param5: p[4],
                    param6: p[5],
                    param7: p[6],
                    command: self.command,
                    target_system: self.target.system,
                    target_component: self.target.component,
                    confirmation: (self.attempts.tries - 1).min(255) as u8,
                }));
                None
            }
        }
    }
}
