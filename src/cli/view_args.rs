//! Radiance view options on the command line (`-vf file`, `-vp x y z`, …)
//! and rpict's `-x`, `-y` and `-pa`.
//!
//! clap cannot express Radiance's two-letter single-dash options, so
//! [`extract_view_options`] lifts them out of argv before clap runs and
//! leaves a `--view-spec` the flattened [`ViewArgs`] picks up.

use crate::scene::view::View;
use clap::Args;

#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    /// Radiance view options, gathered from `-vf`, `-vt?`, `-vp`, `-vd`, `-vu`, `-vh`, `-vv`, … (internal).
    #[arg(long = "view-spec", hide = true, allow_hyphen_values = true, num_args = 1)]
    pub view_spec: Vec<String>,
    /// Maximum image width in pixels (rpict -x).
    #[arg(short = 'x', default_value_t = 512)]
    pub x: u32,
    /// Maximum image height in pixels (rpict -y).
    #[arg(short = 'y', default_value_t = 512)]
    pub y: u32,
    /// Pixel aspect ratio (rpict -pa); 0 keeps -x and -y exactly.
    #[arg(long = "pa", default_value_t = 1.0)]
    pub pa: f64,
}

impl ViewArgs {
    /// The view and the final resolution, as rpict computes them.
    pub fn resolve(&self) -> anyhow::Result<(View, u32, u32)> {
        anyhow::ensure!(self.x > 0 && self.y > 0, "-x and -y must be at least 1");
        anyhow::ensure!(self.x <= 16384 && self.y <= 16384, "-x and -y must be at most 16384");
        anyhow::ensure!(self.pa.is_finite() && self.pa >= 0.0, "-pa must be a non-negative number");
        let mut view = View::default();
        let mut i = 0;
        while i < self.view_spec.len() {
            let n = view.apply_args(&self.view_spec[i..], "command line")?;
            anyhow::ensure!(n > 0, "command line: unexpected view argument '{}'", self.view_spec[i]);
            i += n;
        }
        view.validate()?;
        let (w, h) = view.resolution(self.x, self.y, self.pa);
        Ok((view, w, h))
    }
}

/// Moves Radiance view options (and `-pa`) out of `args` into
/// `--view-spec` pairs clap understands. Only options after the
/// subcommand name are touched.
pub fn extract_view_options(args: Vec<String>) -> Vec<String> {
    let mut out = Vec::with_capacity(args.len());
    let mut i = 0;
    while i < args.len() {
        let a = &args[i];
        let takes = view_option_arity(a);
        if let Some(n) = takes {
            out.push("--view-spec".to_string());
            out.push(a.clone());
            for k in 1..=n {
                if let Some(v) = args.get(i + k) {
                    out.push("--view-spec".to_string());
                    out.push(v.clone());
                }
            }
            i += n + 1;
        } else if a == "-pa" {
            out.push("--pa".to_string());
            i += 1;
        } else {
            out.push(a.clone());
            i += 1;
        }
    }
    out
}

/// Number of values that follow a view option, or None if `a` is not one.
fn view_option_arity(a: &str) -> Option<usize> {
    match a {
        "-vp" | "-vd" | "-vu" => Some(3),
        "-vh" | "-vv" | "-vo" | "-va" | "-vs" | "-vl" | "-vf" => Some(1),
        _ if a.len() == 4 && a.starts_with("-vt") => Some(0),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn view_options_are_lifted() {
        let args: Vec<String> = ["slowlight", "preview", "a.rad", "-vf", "v.vf", "-vp", "1", "2", "3", "-vtl", "-x", "64", "-pa", "0"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let out = extract_view_options(args);
        assert_eq!(
            out.join(" "),
            "slowlight preview a.rad --view-spec -vf --view-spec v.vf --view-spec -vp --view-spec 1 --view-spec 2 --view-spec 3 --view-spec -vtl -x 64 --pa 0"
        );
    }
}
