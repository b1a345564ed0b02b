//! `--help` of the Radiance-form commands (rpict, rtrace, mkpmap), whose
//! arguments are parsed by hand so Radiance command lines paste verbatim.

pub const RPICT: &str = "\
Radiance's rpict from a transient photon map: writes a Radiance HDR frame to stdout (or -o FILE).

Usage: slowlight rpict -ap MAP.tpm N [T] [view] [options] SCENE.rad... > frame.hdr

  -ap MAP N [T]      photon map, photons per estimate N, and a time T (5e-9, 5ns, 250ps);
                     without T the frame is steady (W/sr/m²); with T it is the radiance
                     density at T (W/sr/m²/s). MAP may be a comma list of progressive passes
  -vf FILE, -vp/-vd/-vu/-vh/-vv/-vs/-vl/-vt?/-vo/-va
                     the view, as Radiance reads it
  -x N, -y N         maximum width and height in pixels (default 512)
  -pa R              pixel aspect ratio (0 keeps -x and -y exactly)
  -ps N, --spp N     eye rays per pixel (default 1)
  -ab 1 -ad M        final gather of M rays at each eye hit (-ab 0: none)
  -am R              bound on the search radius, scene units (0 = automatic)
  -e X, --exposure X PNG exposure multiplier
  -o FILE            output file (.hdr, .png, .exr, .npy); repeatable
  --shadow-samples N shadow rays per source (1–4096), --shadow-pilots
  --no-interp        estimate every pixel (no interpolation between rows)
  --quantity, --clock, --kernel, --pulse-shape, --bounces, --source, --pulse,
  --time-scale, --direct, --time-blur, --gather, --alpha, --late-bandwidth
                     as for `slowlight render` (see `slowlight render --help`)
  --passes P, --pass-of K/P
                     progressive passes, and one pass's partial output (`slowlight merge`);
                     row shards are `slowlight render --shard K/N`
  --allow-shell      run `!command` lines other than the built-in generators
  --illum-as-alternate
                     read every illum as its alternate material
  Radiance's -aa -ar -as -av -aw -lw -dj -ds -dt -dc -dr -dp -ss -st -pj -pm -pd -t -sj
  and -i -w -u -bv are accepted and have no effect (a note says so).
";

pub const RTRACE: &str = "\
Radiance's rtrace from a transient photon map: reads `x y z dx dy dz` lines on stdin and
prints one value per line (R G B), in input order. The lines already waiting (up to
1024) are computed together on all threads, each with its own random stream, so the
values do not depend on the thread count; a lone line is answered at once.

Usage: slowlight rtrace [-h] [-I] -ap MAP.tpm N [T] [options] SCENE.rad... < points.txt

  -ap MAP N [T]      photon map, photons per estimate N (default 50), and a time T
                     (5e-9, 5ns); without T steady values. MAP may be a comma list of passes
  -I, -i             irradiance at the points (W/m², or W/m²/s at a time) instead of
                     radiance along the rays (W/sr/m², W/sr/m²/s)
  -h                 no header (-h+ restores it)
  -ab 1 -ad M        final gather of M rays at each point
  -am R              bound on the search radius, scene units
  -o FILE            write to FILE (needed for --shard and --pass-of partial outputs)
  --shadow-pilots, --allow-shell, --illum-as-alternate, --passes P, --pass-of K/P,
  --shard K/N, --quantity, --clock, --kernel, --pulse-shape, --bounces, --source,
  --pulse, --time-scale, --direct, --time-blur, --gather, --alpha, --late-bandwidth
                     as for rpict (`slowlight rpict --help`)
  Radiance's -aa -ar -as -av -aw -lw -lr -dj -ds -dt -dc -dr -dp -ss -st -n
  and -w -u -ov -fa are accepted and have no effect.
";

pub const MKPMAP: &str = "\
Radiance's mkpmap for transient maps: traces photons from every source and writes a .tpm:
28 B per photon, plus 4 B per indirect photon for the 3D search index that frames, rtrace
and probes then read instead of building (not in shards or maps built with --mem).

Usage: slowlight mkpmap -apt MAP.tpm COUNT C [options] SCENE.rad...

  -apt MAP COUNT C   the map, the photons to store (100k, 2m, 1.5e6) and the speed of
                     light C in scene units per second (2.99792458e11 for mm, 2.99792458e8 for m)
  -apo MOD, -apO FILE
                     photon ports: the surfaces of modifier MOD (or those listed in FILE);
                     -apo+ / -apo- / -apo0: forward, backward or both sides, as in Radiance
  -apr SEED          random seed (default 0)
  -lr N, -apm N      bounce limit (0 = none)
  -ld L              maximum path length in scene units
  -fo+, -fo-         overwrite an existing map, or refuse to (the default)
  -n N               worker threads
  -v                 print the tracing and build times
  -t S               accepted (progress is always shown on a terminal)
  --pass I           progressive pass I's map (seeded by I; 0 = the plain map)
  --shard K/N        trace shard K of N (`slowlight merge-maps` joins them)
  --mem SIZE         memory budget (8G, 512M): build out of core past it
  --backend bvh|embree, --allow-shell, --illum-as-alternate
  Radiance's -apg -apc -apd -apv -apC -app (other map types) are refused; -apD and -apM
  are accepted and have no effect.
";

/// Prints `text` and returns true when `args` asks for help.
pub fn asked(args: &[String], text: &str) -> bool {
    let yes = args.iter().any(|a| a == "--help");
    if yes {
        print!("{text}");
    }
    yes
}
