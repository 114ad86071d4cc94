//! Write the synthetic PX4 logs of [`hybrid_tests::synthetic_ulog`] into hybrid-ulog's test
//! data (or into the directory given).

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../crates/hybrid-ulog/tests/data"
        )
        .into()
    });
    for (file, scenario) in hybrid_tests::synthetic_ulog::LOGS {
        let path = std::path::Path::new(&dir).join(file);
        std::fs::write(
            &path,
            hybrid_tests::synthetic_ulog::baseline_flight_log(scenario)?,
        )?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
