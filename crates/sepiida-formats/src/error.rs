//! The one error type of the crate: every variant names the file it is about.

use std::path::PathBuf;

/// What went wrong reading a glider file. Every variant names the file; the format errors
/// also give the byte offset and what the reader expected there.
#[derive(Debug, thiserror::Error)]
pub enum FormatError {
    /// The file (or cache folder) could not be read at all.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The bytes are not what the format allows at this place.
    #[error("{path}: byte {offset}{stream}: expected {expected}, found {found}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Byte offset of the problem (in the decompressed stream for compressed files).
        offset: u64,
        /// " of the decompressed stream" for compressed files, empty otherwise.
        stream: &'static str,
        /// What the format requires there.
        expected: String,
        /// What the file holds instead.
        found: String,
    },
    /// The file ends before the format says it may.
    #[error("{path}: truncated at byte {offset}{stream}: {what}")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Where the bytes ran out (decompressed stream for compressed files).
        offset: u64,
        /// " of the decompressed stream" for compressed files, empty otherwise.
        stream: &'static str,
        /// What was being read.
        what: String,
    },
    /// A header value the reader does not support.
    #[error("{path}: header field `{field}` is {value:?}; supported: {allowed}")]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// The header field.
        field: String,
        /// Its value in the file.
        value: String,
        /// What this reader accepts.
        allowed: String,
    },
    /// The file's sensor list is factored out into a cache file that is not there.
    #[error(
        "{path}: its sensor list (sensor_list_crc {crc}) is in a cache file {crc}.cac, \
         which is not in {cache_dir} (looked for {crc}.cac and {crc}.ccc, any letter case)"
    )]
    MissingCache {
        /// The data file.
        path: PathBuf,
        /// The header's sensor_list_crc.
        crc: String,
        /// The folder that was searched.
        cache_dir: PathBuf,
    },
    /// A requested variable or sensor is not in the file.
    #[error("{path}: no {kind} named `{name}` in this file{hint}")]
    NoSuchVariable {
        /// The file (or, for a mission, the first file).
        path: PathBuf,
        /// "sensor" or "variable".
        kind: &'static str,
        /// The requested name.
        name: String,
        /// Extra explanation (e.g. listed but not stored in this file).
        hint: String,
    },
    /// A value is outside the range the computation allows.
    #[error("{path}: {field} = {value} is outside {allowed}")]
    OutOfRange {
        /// The file the value came from (or a description of the input).
        path: PathBuf,
        /// The field.
        field: String,
        /// The value.
        value: f64,
        /// The allowed range.
        allowed: String,
    },
    /// The NetCDF/HDF5 layer could not read the file or a variable.
    #[error("{path}: NetCDF: {what}: {message}")]
    NetCdf {
        /// The file.
        path: PathBuf,
        /// What was being read.
        what: String,
        /// The reader's message.
        message: String,
    },
    /// Inputs that cannot be combined (e.g. no overlap in time between flight and science files).
    #[error("{what}")]
    Inconsistent {
        /// The explanation, naming the files.
        what: String,
    },
}

/// Result with [`FormatError`].
pub type Result<T> = std::result::Result<T, FormatError>;
