//! Criterion benchmarks of hybrid-attitude live in this crate's `benches/` folder
//! (`cargo bench -p hybrid-benches`); this library is empty on purpose.
