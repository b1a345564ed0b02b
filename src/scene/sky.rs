//! Native sky generators (`gensky`, `gendaylit`) and sky brightness functions.
//! (being written)

/// Radiance `gensky ARGS`: returns the primitives as Radiance text.
pub fn gensky(_args: &[String]) -> Result<String, String> {
    Err("gensky is not implemented yet".into())
}

/// Radiance `gendaylit ARGS`: returns the primitives as Radiance text.
pub fn gendaylit(_args: &[String]) -> Result<String, String> {
    Err("gendaylit is not implemented yet".into())
}
