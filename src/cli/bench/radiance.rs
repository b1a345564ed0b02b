//! Finding Radiance (`--radiance DIR`, PATH or pyradiance) and running its
//! oconv and mkpmap on the benchmark scene.

use super::*;

/// A Radiance installation: its bin folder and, if it has one beside it,
/// the library path its programs need (`rayinit.cal`).
#[derive(Debug)]
pub(super) struct Radiance {
    pub(super) bin: PathBuf,
    pub(super) raypath: Option<std::ffi::OsString>,
    pub(super) version: String,
}

pub(super) const RADIANCE_TOOLS: [&str; 3] = ["oconv", "mkpmap", "rpict"];

pub(super) fn has_tools(dir: &Path) -> bool {
    RADIANCE_TOOLS.iter().all(|t| dir.join(t).is_file())
}

impl Radiance {
    pub(super) fn at(bin: PathBuf) -> Radiance {
        // pyradiance keeps rayinit.cal in ../lib, an installation in ../lib/ray.
        let lib = [bin.join("../lib"), bin.join("../lib/ray")].into_iter().find(|d| d.join("rayinit.cal").is_file());
        let raypath = lib.map(|lib| {
            let mut paths = vec![PathBuf::from("."), lib];
            if let Some(old) = std::env::var_os("RAYPATH") {
                paths.extend(std::env::split_paths(&old));
            }
            std::env::join_paths(paths).unwrap_or_default()
        });
        let mut r = Radiance { bin, raypath, version: String::new() };
        r.version = r
            .command("rpict")
            .arg("-version")
            .output()
            .ok()
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
            .filter(|v| !v.is_empty())
            .unwrap_or_else(|| "Radiance".to_string());
        r
    }

    pub(super) fn command(&self, tool: &str) -> Command {
        let mut cmd = Command::new(self.bin.join(tool));
        if let Some(p) = &self.raypath {
            cmd.env("RAYPATH", p);
        }
        cmd
    }
}

pub(super) fn find_radiance(opts: &RadianceOpts) -> anyhow::Result<Option<Radiance>> {
    if opts.no_radiance {
        return Ok(None);
    }
    if let Some(dir) = &opts.radiance {
        anyhow::ensure!(
            has_tools(dir),
            "{}: --radiance needs Radiance's bin folder, with {}",
            dir.display(),
            RADIANCE_TOOLS.join(", ")
        );
        return Ok(Some(Radiance::at(dir.clone())));
    }
    let on_path = std::env::var_os("PATH").and_then(|p| std::env::split_paths(&p).find(|d| has_tools(d)));
    let from_python = || {
        let out = Command::new("python3")
            .args(["-c", "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))"])
            .output()
            .ok()
            .filter(|o| o.status.success())?;
        let bin = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()).join("bin");
        has_tools(&bin).then_some(bin)
    };
    match on_path.or_else(from_python) {
        Some(bin) => Ok(Some(Radiance::at(bin))),
        None => {
            eprintln!("bench: Radiance not found (give --radiance DIR, or pip install pyradiance==1.3.1); slowlight figures only");
            Ok(None)
        }
    }
}

/// The stored photon count in `mkpmap -v` output: `Saving FILE (N photons)`.
pub(super) fn radiance_stored(stderr: &str) -> Option<u64> {
    stderr
        .lines()
        .filter(|l| l.trim_start().starts_with("Saving"))
        .find_map(|l| l.rsplit_once('(')?.1.split_whitespace().next()?.parse().ok())
}

/// `oconv cornell.rad > cornell.oct` in `dir`.
pub(super) fn radiance_octree(rad: &Radiance, dir: &Path) -> anyhow::Result<Measured> {
    let mut cmd = rad.command("oconv");
    cmd.current_dir(dir).arg("cornell.rad");
    measure(&mut cmd, "oconv", &dir.join("cornell.oct"), &dir.join("oconv.err"))
}

/// `mkpmap -v -apg cornell.gpm N -n THREADS -fo+ cornell.oct` in `dir`:
/// its time and the stored count it prints.
pub(super) fn radiance_mkpmap(rad: &Radiance, dir: &Path, photons: u64, threads: usize) -> anyhow::Result<(Measured, u64)> {
    let mut cmd = rad.command("mkpmap");
    cmd.current_dir(dir).args([
        "-v",
        "-apg",
        "cornell.gpm",
        &photons.to_string(),
        "-n",
        &threads.to_string(),
        "-fo+",
        "cornell.oct",
    ]);
    let err = dir.join("mkpmap.err");
    let m = measure(&mut cmd, "Radiance mkpmap", &dir.join("mkpmap.out"), &err)?;
    let text = std::fs::read_to_string(&err).unwrap_or_default();
    let stored = radiance_stored(&text)
        .with_context(|| format!("{}: no 'Saving FILE (N photons)' line in mkpmap -v output", err.display()))?;
    Ok((m, stored))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    pub(super) fn radiance_stored_count_is_read_from_mkpmap_output() {
        let text = "\nPhoton distribution @ 2 procs\n\tMAIN PASS on source light (128 partitions)\n\nBuilding global photon map\n\nSaving cornell.gpm (998149 photons)\n";
        assert_eq!(radiance_stored(text), Some(998149));
        assert_eq!(radiance_stored("Building global photon map\n"), None);
        assert_eq!(radiance_stored("Saving x.gpm (many photons)\n"), None);
    }

    #[test]
    pub(super) fn radiance_folder_must_have_the_tools() {
        let dir = tempfile::tempdir().unwrap();
        let opts = |d: &Path| RadianceOpts { radiance: Some(d.to_path_buf()), no_radiance: false, json: None };
        let e = find_radiance(&opts(dir.path())).unwrap_err().to_string();
        assert!(e.contains("oconv, mkpmap, rpict"), "{e}");
        for t in RADIANCE_TOOLS {
            std::fs::write(dir.path().join(t), "").unwrap();
        }
        let r = find_radiance(&opts(dir.path())).unwrap().unwrap();
        assert_eq!(r.bin, dir.path());
        // No rayinit.cal beside it: RAYPATH is left to the environment.
        assert!(r.raypath.is_none());
        let none = RadianceOpts { radiance: None, no_radiance: true, json: None };
        assert!(find_radiance(&none).unwrap().is_none());
    }
}
