//! The parameter protocol: PARAM_REQUEST_LIST (a stream to the requester), PARAM_REQUEST_READ,
//! PARAM_SET. A name or index the registry does not have is answered with PARAM_ERROR (the
//! message the common dialect now has for it) and a STATUSTEXT naming it (for clients that
//! predate PARAM_ERROR, and for the operator).

use super::streams::Job;
use super::{Request, Sender, VehicleLink};
use crate::mapping::{self, chars, text_of, value_from_wire};
use mavlink::dialects::common::*;
use sepiida_fsw::FlightSoftware;
use sepiida_fsw::params::SPECS;

impl<P: Copy + PartialEq> VehicleLink<P> {
    /// PARAM_REQUEST_LIST: the whole list, streamed to the requester at the stream rate. A
    /// repeated request restarts the list rather than adding a second one.
    pub(super) fn param_list(&mut self, rq: &Request<P>, out: &mut Vec<MavMessage>) {
        if !rq.reads_ok {
            return self.refuse_unsigned(rq.now_s, "PARAM_REQUEST_LIST", out);
        }
        self.start_stream(rq, Job::Params { next: 0 });
    }

    pub(super) fn param_read(
        &mut self,
        rq: &Request<P>,
        r: &PARAM_REQUEST_READ_DATA,
        fsw: &FlightSoftware,
        out: &mut Vec<MavMessage>,
    ) {
        if !rq.reads_ok {
            return self.refuse_unsigned(rq.now_s, "PARAM_REQUEST_READ", out);
        }
        let n = SPECS.len();
        let found = if r.param_index >= 0 {
            let i = r.param_index as usize;
            SPECS.get(i).map(|s| (i, s))
        } else {
            let name = text_of(&r.param_id);
            SPECS.iter().enumerate().find(|(_, s)| s.name == name)
        };
        match found {
            Some((i, spec)) => {
                let v = fsw.params().get(spec.name).unwrap_or(spec.default);
                out.push(mapping::param_value(spec, v, i, n));
            }
            None => {
                out.push(param_error(
                    rq.sender,
                    &text_of(&r.param_id),
                    r.param_index,
                    MavParamError::MAV_PARAM_ERROR_DOES_NOT_EXIST,
                ));
                let text = if r.param_index >= 0 {
                    format!("no parameter with index {} (count {n})", r.param_index)
                } else {
                    format!("no parameter named `{}`", text_of(&r.param_id))
                };
                self.text(MavSeverity::MAV_SEVERITY_WARNING, &text, out);
            }
        }
    }

    pub(super) fn param_set(
        &mut self,
        rq: &Request<P>,
        p: &PARAM_SET_DATA,
        fsw: &mut FlightSoftware,
        out: &mut Vec<MavMessage>,
    ) {
        let name = text_of(&p.param_id);
        let Some((index, spec)) = SPECS.iter().enumerate().find(|(_, s)| s.name == name) else {
            if !rq.signed {
                return self.refuse_unsigned(rq.now_s, "PARAM_SET", out);
            }
            // No value to answer with: PARAM_ERROR, and the reason (it names the
            // parameter, which is how an older client tells it is the answer to its set).
            out.push(param_error(
                rq.sender,
                &name,
                -1,
                MavParamError::MAV_PARAM_ERROR_DOES_NOT_EXIST,
            ));
            self.text(
                MavSeverity::MAV_SEVERITY_ERROR,
                &format!("no parameter named `{name}`"),
                out,
            );
            return;
        };
        let current = fsw.params().get(spec.name).unwrap_or(spec.default);
        if !rq.signed {
            self.refuse_unsigned(rq.now_s, "PARAM_SET", out);
            out.push(param_error(
                rq.sender,
                spec.name,
                index as i16,
                MavParamError::MAV_PARAM_ERROR_PERMISSION_DENIED,
            ));
        } else if p.param_value == current as f32 {
            // The value the GCS was shown, sent back: keep the exact f64 rather than the
            // f32 rounding of it.
        } else if let Err(e) = fsw.set_param(spec.name, value_from_wire(p.param_value)) {
            self.text(MavSeverity::MAV_SEVERITY_ERROR, &e.to_string(), out);
            out.push(param_error(
                rq.sender,
                spec.name,
                index as i16,
                MavParamError::MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE,
            ));
        }
        // The value in force, as the classic protocol answers every set.
        let now = fsw.params().get(spec.name).unwrap_or(current);
        out.push(mapping::param_value(spec, now, index, SPECS.len()));
    }
}

/// PARAM_ERROR for `name`/`index` to `to`.
fn param_error(to: Sender, name: &str, index: i16, error: MavParamError) -> MavMessage {
    MavMessage::PARAM_ERROR(PARAM_ERROR_DATA {
        param_index: index,
        target_system: to.system,
        target_component: to.component,
        param_id: chars(name),
        error,
    })
}
