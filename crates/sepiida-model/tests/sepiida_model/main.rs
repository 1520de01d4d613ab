//! `sepiida-model`'s integration tests, one test binary: the trim solver against published
//! glides and the vehicle file's messages.

mod trim;
mod vehicle_file;
