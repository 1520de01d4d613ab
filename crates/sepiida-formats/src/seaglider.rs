//! Seaglider basestation per-dive NetCDF-4 files: not written yet (next commit).
