//! `slowlight check`: parse a scene and summarise it.

use super::args::parse_units;
use crate::scene::{parser::LoadOptions, Scene};
use crate::photons::emitter::Emitters;
use clap::Args;
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct CheckArgs {
    #[arg(required = true, value_name = "SCENE.rad")]
    pub scene: Vec<PathBuf>,
    /// Allow shell `!command` lines (off by default).
    #[arg(long)]
    pub allow_shell: bool,
    /// Scene length unit (mm, cm, m, in, ft or metres per unit), for powers in W.
    #[arg(long, short = 'u', default_value = "m")]
    pub units: String,
}

pub fn run(a: CheckArgs) -> anyhow::Result<()> {
    let mpu = parse_units(&a.units).map_err(anyhow::Error::msg)?;
    let scene = Scene::load(&a.scene, &LoadOptions { allow_shell: a.allow_shell, ..LoadOptions::default() })?;
    print!("{}", summary(&scene, mpu, &a.units));
    Ok(())
}

fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        format!("{n} {word}")
    } else {
        format!("{n} {word}s")
    }
}

/// Distinct names in the order met, at most 12 of them (octrees of
/// imported models repeat one name thousands of times).
fn name_list(names: &[&str]) -> String {
    const SHOWN: usize = 12;
    let mut seen = std::collections::HashSet::new();
    let distinct: Vec<&str> = names.iter().copied().filter(|n| seen.insert(*n)).collect();
    let mut text = distinct.iter().take(SHOWN).copied().collect::<Vec<_>>().join(", ");
    if distinct.len() > SHOWN {
        text += &format!(", … {} more", distinct.len() - SHOWN);
    }
    if names.len() > distinct.len() {
        text += &format!(" ({} definitions)", names.len());
    }
    text
}

/// The human-readable summary printed by `check` (and the demo).
pub fn summary(scene: &Scene, meters_per_unit: f64, unit: &str) -> String {
    let mut out = String::new();
    let files: Vec<String> = scene.files.iter().map(|f| f.display().to_string()).collect();
    out += &format!("files read: {}\n", files.join(", "));
    let mut by_type: BTreeMap<&str, usize> = BTreeMap::new();
    for s in &scene.surfaces {
        *by_type.entry(s.shape.type_name()).or_default() += 1;
    }
    let surf: Vec<String> = by_type.iter().map(|(t, n)| plural(*n, t)).collect();
    out += &format!("surfaces: {} ({})\n", scene.surfaces.len(), surf.join(", "));
    if !scene.instances.is_empty() {
        let stored: usize = scene.objects.iter().map(|o| o.surfaces.len()).sum();
        out += &format!("instances: {} of {} (octrees and meshes; their {stored} surfaces stored once)\n", scene.instances.len(), plural(scene.objects.len(), "object"));
    }
    let mut mats: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for m in &scene.materials {
        mats.entry(m.material.type_name()).or_default().push(&m.name);
    }
    out += &format!("materials: {}\n", scene.materials.len());
    for (t, names) in &mats {
        out += &format!("  {t:<11} {}\n", name_list(names));
    }
    let emitters = Emitters::from_scene(scene, meters_per_unit);
    out += &format!("light sources: {}\n", emitters.list.len());
    for e in &emitters.list {
        out += &format!(
            "  {:<20} {:<10} {:<10} {:.4} {:.4} {:.4} W\n",
            e.name, e.kind, e.modifier, e.power[0], e.power[1], e.power[2]
        );
    }
    let distant = scene.surfaces.iter().filter(|s| matches!(s.shape, crate::scene::Shape::Source { .. })).count();
    if distant > 0 {
        out += &format!("distant sources: {distant}\n");
    }
    let p = emitters.total_power();
    out += &format!("total emitted power: {:.4} {:.4} {:.4} W (R G B, scene unit {unit})\n", p[0], p[1], p[2]);
    match scene.bounds() {
        Some((lo, hi)) => {
            out += &format!(
                "bounding box: ({}, {}, {}) to ({}, {}, {}) {unit}\n",
                lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
            )
        }
        None => out += "bounding box: empty\n",
    }
    out
}
