//! Native `!xform`: Radiance's `xform` (src/gen/xform.c, src/common/xf.c)
//! without a subprocess.
//!
//! Command line, as in Radiance (options before the transforms):
//!
//! ```text
//! xform [-m mod] [-n name] [-c|-e] [-I] [-t x y z] [-rx|-ry|-rz deg] [-s f]
//!       [-mx|-my|-mz] [-i N] [-a N] ... file ...
//! ```
//!
//! * Transforms apply left to right; `-i N` repeats the transforms that follow
//!   it (up to the next `-i`) N times.
//! * `-a N` makes N copies, copy k with the transforms after `-a` applied k
//!   times; copies are named `a<k>.id`, or `name.<k>.id` with `-n name`.
//!   Several `-a` nest, as in Radiance (`a0.1.id`).
//! * `-n name` prefixes surface identifiers (`name.id`; several `-n` join with
//!   dots); `-m mod` replaces surface modifiers (the first `-m` wins); neither
//!   touches materials, whose names stay global.
//! * `-I` turns surfaces inside out; a mirroring transform (odd number of
//!   `-m?` or a negative `-s`) reverses polygon vertex order so normals stay
//!   on the right side.
//! * `-f file`: each line of the file (blank and `#` lines skipped) holds
//!   more arguments that replace `-f file`, one copy per line, named
//!   `i<k>.id` (or `name.<k>.id` after `-n name`), as xform's `doargf`.
//! * Without files xform reads standard input: in a scene, the output of
//!   the native command before it in a pipeline (`!genbox ... | xform ...`).
//! * `-c` and `-e` are accepted; commands inside the files are always
//!   expanded, relative to the directory of the file holding them (the
//!   output is the same: `-c` only defers the expansion to the reader).
//!
//! * Surfaces are transformed by [`XformCtx::surface`]. Radiance's xform
//!   appends its transform words (`-rz 30 -t 1 0 0`) to the string
//!   arguments of patterns, textures, mixtures and instances; here their
//!   builders get the same transform as [`XformCtx::xf`] instead.
//!
//! Math is in f64 with Radiance's row-vector convention (`p' = p·M`).

/// 4×4 matrix, row-vector convention: row 3 holds the translation.
pub type Mat4 = [[f64; 4]; 4];

const IDENT: Mat4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

/// Most copies one `!xform` may make (product of its `-a` counts), and the
/// largest `-i` count: far beyond real scenes, small enough to never hang.
pub const MAX_COPIES: u64 = 1_000_000;
/// Most `-a` options in one command (each nests the command once more).
const MAX_ARRAYS: usize = 16;

fn mul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut c = [[0.0; 4]; 4];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// An affine transform that preserves aspect ratio, with its scale factor
/// (signed while being built: negative means mirrored).
#[derive(Clone, Debug, PartialEq)]
pub struct Transform {
    pub m: Mat4,
    pub sca: f64,
}

impl Transform {
    pub const IDENTITY: Transform = Transform { m: IDENT, sca: 1.0 };

    pub fn point(&self, p: [f64; 3]) -> [f64; 3] {
        let m = &self.m;
        std::array::from_fn(|j| p[0] * m[0][j] + p[1] * m[1][j] + p[2] * m[2][j] + m[3][j])
    }

    pub fn vector(&self, v: [f64; 3]) -> [f64; 3] {
        let m = &self.m;
        std::array::from_fn(|j| v[0] * m[0][j] + v[1] * m[1][j] + v[2] * m[2][j])
    }

    /// `self` first, then `after`.
    pub fn then(&self, after: &Transform) -> Transform {
        Transform {
            m: mul(&self.m, &after.m),
            sca: self.sca * after.sca,
        }
    }
}

fn is_num(s: &str) -> bool {
    s.parse::<f64>().is_ok_and(f64::is_finite)
}

fn num(args: &[String], i: usize) -> f64 {
    args[i].parse().unwrap_or(0.0)
}

/// Radiance's `xf()`: reads transform options from the start of `args` and
/// returns the transform and the number of arguments used. Stops at the
/// first argument that is not a transform option.
pub fn parse_transform(args: &[String]) -> Result<(Transform, usize), String> {
    let mut total = Transform::IDENTITY;
    let mut block = Transform::IDENTITY;
    let mut icnt: u64 = 1;
    let mut i = 0;
    let need = |i: usize, n: usize| -> Result<(), String> {
        if args.len() > i + n && args[i + 1..=i + n].iter().all(|a| is_num(a)) {
            Ok(())
        } else {
            Err(format!(
                "'{}' needs {} number{}",
                args[i],
                n,
                if n > 1 { "s" } else { "" }
            ))
        }
    };
    while i < args.len() {
        let mut m = IDENT;
        let mut sca = 1.0;
        match args[i].as_str() {
            "-t" => {
                need(i, 3)?;
                for (j, t) in m[3].iter_mut().take(3).enumerate() {
                    *t = num(args, i + 1 + j);
                }
                i += 3;
            }
            opt @ ("-rx" | "-ry" | "-rz") => {
                need(i, 1)?;
                let a = num(args, i + 1).to_radians();
                let (s, c) = a.sin_cos();
                let (u, v) = match opt {
                    "-rx" => (1, 2),
                    "-ry" => (2, 0),
                    _ => (0, 1),
                };
                m[u][u] = c;
                m[v][v] = c;
                m[u][v] = s;
                m[v][u] = -s;
                i += 1;
            }
            "-s" => {
                need(i, 1)?;
                let f = num(args, i + 1);
                if f == 0.0 {
                    return Err("'-s' needs a non-zero scale factor".into());
                }
                for (j, row) in m.iter_mut().enumerate().take(3) {
                    row[j] = f;
                }
                sca = f;
                i += 1;
            }
            opt @ ("-mx" | "-my" | "-mz") => {
                let j = (opt.as_bytes()[2] - b'x') as usize;
                m[j][j] = -1.0;
                sca = -1.0;
            }
            "-i" => {
                let n = args.get(i + 1).and_then(|s| s.parse::<i64>().ok());
                let Some(n) = n else {
                    return Err("'-i' needs an integer count".into());
                };
                for _ in 0..icnt {
                    total = total.then(&block);
                }
                if n > MAX_COPIES as i64 {
                    return Err(format!("'-i {n}' repeats too often (at most {MAX_COPIES})"));
                }
                icnt = n.max(0) as u64;
                block = Transform::IDENTITY;
                i += 2;
                continue;
            }
            _ => break,
        }
        block = block.then(&Transform { m, sca });
        i += 1;
    }
    for _ in 0..icnt {
        total = total.then(&block);
    }
    Ok((total, i))
}

/// Surface types, as far as transforms care.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurfKind {
    Polygon,
    Sphere,
    Bubble,
    Ring,
    Cylinder,
    Tube,
    Cone,
    Cup,
    Source,
}

impl SurfKind {
    /// The inside-out type (`xform -I`).
    pub fn inverse(self) -> SurfKind {
        use SurfKind::*;
        match self {
            Sphere => Bubble,
            Bubble => Sphere,
            Cylinder => Tube,
            Tube => Cylinder,
            Cone => Cup,
            Cup => Cone,
            k => k,
        }
    }

    /// Whether this is an inside-out type (`bubble`, `tube`, `cup`).
    pub fn inside_out(self) -> bool {
        matches!(self, SurfKind::Bubble | SurfKind::Tube | SurfKind::Cup)
    }
}

/// Everything an enclosing `!xform` does to the primitives it reads.
#[derive(Clone, Debug)]
pub struct XformCtx {
    /// Total transform; `sca` is positive here.
    pub xf: Transform,
    /// Reverse polygon vertex order (mirrored xor inverted).
    pub reverse: bool,
    /// `-I`: surfaces inside out.
    pub invert: bool,
    pub newmod: Option<String>,
    pub prefix: Option<String>,
    identity: bool,
}

impl XformCtx {
    /// The top level: no transform at all.
    pub fn identity() -> Self {
        XformCtx {
            xf: Transform::IDENTITY,
            reverse: false,
            invert: false,
            newmod: None,
            prefix: None,
            identity: true,
        }
    }

    /// `self` for a file read inside `outer`'s file: the inner transform
    /// applies first, the outer `-m` wins, prefixes nest as `outer.inner`.
    pub fn within(&self, outer: &XformCtx) -> XformCtx {
        let prefix = match (&outer.prefix, &self.prefix) {
            (Some(o), Some(i)) => Some(format!("{o}.{i}")),
            (o, i) => o.clone().or_else(|| i.clone()),
        };
        XformCtx {
            xf: self.xf.then(&outer.xf),
            reverse: self.reverse ^ outer.reverse,
            invert: self.invert ^ outer.invert,
            newmod: outer.newmod.clone().or_else(|| self.newmod.clone()),
            prefix,
            identity: false,
        }
    }

    /// Surface identifier after `-n`.
    pub fn name(&self, id: &str) -> String {
        match &self.prefix {
            Some(p) => format!("{p}.{id}"),
            None => id.to_string(),
        }
    }

    /// A length (radius, glow distance).
    pub fn length(&self, x: f64) -> f64 {
        x * self.xf.sca
    }

    /// Transforms `r[0..3]` as a point in place.
    pub fn point(&self, r: &mut [f64]) {
        let p = self.xf.point([r[0], r[1], r[2]]);
        r[..3].copy_from_slice(&p);
    }

    /// Transforms `r[0..3]` as a direction in place (its length scales too).
    pub fn vector(&self, r: &mut [f64]) {
        let v = self.xf.vector([r[0], r[1], r[2]]);
        r[..3].copy_from_slice(&v);
    }

    /// Transforms a surface's real arguments in place (counts already
    /// checked) and returns its type after `-I`. As xform.c.
    pub fn surface(&self, kind: SurfKind, r: &mut [f64]) -> SurfKind {
        if self.identity {
            return kind;
        }
        let kind = if self.invert { kind.inverse() } else { kind };
        use SurfKind::*;
        match kind {
            Polygon => {
                if self.reverse {
                    let n = r.len() / 3;
                    for k in 0..n / 2 {
                        for j in 0..3 {
                            r.swap(3 * k + j, 3 * (n - 1 - k) + j);
                        }
                    }
                }
                for v in r.chunks_exact_mut(3) {
                    self.point(v);
                }
            }
            Sphere | Bubble => {
                self.point(r);
                r[3] = self.length(r[3]);
            }
            Cone | Cup | Cylinder | Tube => {
                self.point(&mut r[0..3]);
                self.point(&mut r[3..6]);
                for x in &mut r[6..] {
                    *x = self.length(*x);
                }
            }
            Ring => {
                self.point(&mut r[0..3]);
                self.vector(&mut r[3..6]);
                if self.invert {
                    for x in &mut r[3..6] {
                        *x = -*x;
                    }
                }
                r[6] = self.length(r[6]);
                r[7] = self.length(r[7]);
            }
            Source => self.vector(r),
        }
        kind
    }

    /// Dielectric transmission is per unit length, so it changes with scale.
    pub fn transmission(&self, t: f64) -> f64 {
        if self.identity {
            t
        } else {
            t.powf(1.0 / self.xf.sca)
        }
    }
}

/// One copy of an `!xform`: the transform and the files it reads.
#[derive(Clone, Debug)]
pub struct XformRun {
    pub ctx: XformCtx,
    pub files: Vec<String>,
}

/// Error from [`for_each_run`]: a bad xform command line, or the callback's.
#[derive(Debug)]
pub enum RunError<E> {
    Args(String),
    Inner(E),
}

/// Reads an `-f` argument file by name.
pub type ArgFile<'a> = &'a dyn Fn(&str) -> Result<String, String>;

/// Parses an xform command line (`args[0]` is `xform`) and calls `f` for
/// each copy it makes, in Radiance's order; `argfile` reads `-f` files.
/// A run without files reads standard input (the command before it).
pub fn for_each_run<E>(
    args: &[String],
    argfile: ArgFile,
    f: &mut dyn FnMut(XformRun) -> Result<(), E>,
) -> Result<(), RunError<E>> {
    runs(args, 1, argfile, 0, f)
}

/// The words of one argument-file line, as xform's `doargf` splits them
/// (a leading `!` and `xform ` dropped, quotes only around whole words).
fn argline_words(line: &str) -> Vec<String> {
    let line = line.strip_prefix('!').unwrap_or(line);
    let line = line.strip_prefix("xform ").unwrap_or(line);
    let mut words = Vec::new();
    let mut rest = line.trim_start();
    while !rest.is_empty() {
        let (word, after) = match rest.chars().next() {
            Some(q @ ('"' | '\'')) => {
                let body = &rest[1..];
                body.find(q).map_or((body, ""), |e| (&body[..e], &body[e + 1..]))
            }
            _ => rest.split_at(rest.find(char::is_whitespace).unwrap_or(rest.len())),
        };
        words.push(word.to_string());
        rest = after.trim_start();
    }
    words
}

/// xform's `doargf`: each line of the file at `args[fi + 1]` replaces
/// `-f file`, making one copy named `i<k>` (or `<-n name>.<k>`).
fn argfile_runs<E>(
    args: &[String],
    fi: usize,
    copies: u64,
    argfile: ArgFile,
    depth: usize,
    f: &mut dyn FnMut(XformRun) -> Result<(), E>,
) -> Result<(), RunError<E>> {
    let file = match args.get(fi + 1) {
        Some(n) if n == "-" => {
            return Err(RunError::Args("'-f -' (arguments from standard input) is not supported".into()))
        }
        Some(n) if !n.starts_with('-') => n,
        _ => return Err(RunError::Args("missing file for -f option".into())),
    };
    if depth >= MAX_ARRAYS {
        return Err(RunError::Args(format!("argument files nested more than {MAX_ARRAYS} deep")));
    }
    let text = argfile(file).map_err(RunError::Args)?.replace("\\\n", " ");
    let lines: Vec<&str> = text.lines().filter(|l| !l.is_empty() && !l.starts_with('#')).collect();
    if lines.is_empty() {
        return Err(RunError::Args(format!("empty argument file \"{file}\"")));
    }
    let total = copies.saturating_mul(lines.len() as u64);
    if total > MAX_COPIES {
        return Err(RunError::Args(format!("{total} copies are too many (at most {MAX_COPIES})")));
    }
    for (k, l) in lines.iter().enumerate() {
        let mut av: Vec<String> = args[..fi].to_vec();
        av.extend(argline_words(l));
        av.extend_from_slice(&args[fi + 2..]);
        match (2..av.len()).find(|&i| av[i - 1] == "-n") {
            Some(i) => av[i] = format!("{}.{k}", av[i]),
            None => {
                av.splice(1..1, ["-n".to_string(), format!("i{k}")]);
            }
        }
        runs(&av, total, argfile, depth + 1, f)?;
    }
    Ok(())
}

fn runs<E>(
    args: &[String],
    copies: u64,
    argfile: ArgFile,
    depth: usize,
    f: &mut dyn FnMut(XformRun) -> Result<(), E>,
) -> Result<(), RunError<E>> {
    if args.iter().filter(|a| *a == "-a").count() > MAX_ARRAYS {
        return Err(RunError::Args(format!(
            "more than {MAX_ARRAYS} '-a' options"
        )));
    }
    if let Some(fi) = args.iter().skip(1).position(|a| a == "-f") {
        return argfile_runs(args, fi + 1, copies, argfile, depth, f);
    }
    let Some(ai) = args.iter().skip(1).position(|a| a == "-a").map(|p| p + 1) else {
        return f(parse_run(args).map_err(RunError::Args)?).map_err(RunError::Inner);
    };
    // doarray(): copy k replaces `-a N` by `-i k` and renames with `-n`.
    let n = args
        .get(ai + 1)
        .and_then(|s| s.parse::<u64>().ok())
        .filter(|&n| n > 0);
    let Some(n) = n else {
        return Err(RunError::Args("missing count for -a option".into()));
    };
    let total = copies.saturating_mul(n);
    if total > MAX_COPIES {
        return Err(RunError::Args(format!(
            "array of {total} copies is too large (at most {MAX_COPIES})"
        )));
    }
    let oldid = (1..args.len())
        .rev()
        .find(|&i| args[i - 1] == "-n")
        .map(|i| args[i].clone());
    for k in 0..n {
        let newid = match &oldid {
            Some(o) => format!("{o}.{k}"),
            None => format!("a{k}"),
        };
        let mut av: Vec<String> = (0..args.len())
            .map(|i| {
                if i > 0 && args[i - 1] == "-n" {
                    newid.clone()
                } else {
                    args[i].clone()
                }
            })
            .collect();
        av[ai] = "-i".into();
        av[ai + 1] = k.to_string();
        if oldid.is_none() {
            av.splice(1..1, ["-n".to_string(), newid]);
        }
        runs(&av, total, argfile, depth, f)?;
    }
    Ok(())
}

/// xform's main() for one copy.
fn parse_run(args: &[String]) -> Result<XformRun, String> {
    let mut newmod = None;
    let mut prefix: Option<String> = None;
    let mut invert = false;
    let mut a = 1;
    while a < args.len() {
        match args[a].as_str() {
            "-m" if a + 1 < args.len() => {
                a += 1;
                newmod.get_or_insert_with(|| args[a].clone());
            }
            "-n" if a + 1 < args.len() => {
                a += 1;
                prefix = Some(match prefix {
                    Some(p) => format!("{p}.{}", args[a]),
                    None => args[a].clone(),
                });
            }
            "-c" | "-e" => {}
            "-I" => invert = !invert,
            _ => break,
        }
        a += 1;
    }
    let (mut xf, used) = parse_transform(&args[a..])?;
    a += used;
    let reverse = (xf.sca < 0.0) ^ invert;
    xf.sca = xf.sca.abs();
    if let Some(bad) = args.get(a).filter(|s| s.starts_with('-')) {
        let hint = if matches!(bad.as_str(), "-m" | "-n" | "-c" | "-e" | "-I") {
            " (options -m, -n, -c, -e and -I must come before the transforms)"
        } else {
            ""
        };
        return Err(format!("command line error at '{bad}'{hint}"));
    }
    let ctx = XformCtx {
        xf,
        reverse,
        invert,
        newmod,
        prefix,
        identity: false,
    };
    Ok(XformRun {
        ctx,
        files: args[a..].to_vec(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sv(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    /// `args.txt` as in xform's manual page: one transform per line.
    fn test_argfile(name: &str) -> Result<String, String> {
        match name {
            "args.txt" => Ok("# rows\n-t 0 0 0\n\n!xform -n row -t 0 1 0 \\\n  -rz 90\n-s 2 'q.rad'\n".into()),
            "empty.txt" => Ok("# nothing\n\n".into()),
            _ => Err(format!("cannot open argument file '{name}'")),
        }
    }

    fn all_runs(cmd: &str) -> Vec<XformRun> {
        let mut v = Vec::new();
        for_each_run::<()>(&sv(cmd), &test_argfile, &mut |r| {
            v.push(r);
            Ok(())
        })
        .unwrap();
        v
    }

    #[test]
    fn transforms_apply_left_to_right() {
        // Rotate (1,0,0) by 90° about z to (0,1,0), then move by (1,2,3).
        let (t, used) = parse_transform(&sv("-rz 90 -t 1 2 3 f.rad")).unwrap();
        assert_eq!(used, 6);
        assert!(close(t.point([1.0, 0.0, 0.0]), [1.0, 3.0, 3.0]));
        assert!(close(t.vector([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]));
        // -rx 90 takes y to z; -ry 90 takes z to x.
        let (t, _) = parse_transform(&sv("-rx 90")).unwrap();
        assert!(close(t.point([0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]));
        let (t, _) = parse_transform(&sv("-ry 90")).unwrap();
        assert!(close(t.point([0.0, 0.0, 1.0]), [1.0, 0.0, 0.0]));
        let (t, _) = parse_transform(&sv("-s 2 -mx -t 1 0 0")).unwrap();
        assert!(close(t.point([1.0, 1.0, 1.0]), [-1.0, 2.0, 2.0]));
        assert_eq!(t.sca, -2.0);
    }

    #[test]
    fn repeat_applies_following_block() {
        // -t once, then (-rz 90) three times: (1,0,0)+(1,0,0) -> rotated 270°.
        let (t, _) = parse_transform(&sv("-t 1 0 0 -i 3 -rz 90")).unwrap();
        assert!(close(t.point([1.0, 0.0, 0.0]), [0.0, -2.0, 0.0]));
        let (t, _) = parse_transform(&sv("-i 0 -t 5 0 0")).unwrap();
        assert!(close(t.point([0.0, 0.0, 0.0]), [0.0, 0.0, 0.0]));
    }

    #[test]
    fn bad_transform_arguments() {
        assert!(parse_transform(&sv("-t 1 2"))
            .unwrap_err()
            .contains("'-t' needs 3 numbers"));
        assert!(parse_transform(&sv("-s 0")).is_err());
        assert!(parse_transform(&sv("-rz nan")).is_err());
        assert!(parse_transform(&sv("-i 99999999999")).is_err());
    }

    #[test]
    fn arrays_are_named_and_stepped_like_radiance() {
        let runs = all_runs("xform -a 3 -t 2 0 0 box.rad");
        assert_eq!(runs.len(), 3);
        for (k, r) in runs.iter().enumerate() {
            assert_eq!(r.ctx.prefix.as_deref(), Some(format!("a{k}").as_str()));
            assert!(close(r.ctx.xf.point([0.0; 3]), [2.0 * k as f64, 0.0, 0.0]));
            assert_eq!(r.files, ["box.rad"]);
        }
        let runs = all_runs("xform -n row -a 2 -t 0 1 0 -a 2 -t 1 0 0 b.rad");
        let got: Vec<_> = runs
            .iter()
            .map(|r| (r.ctx.prefix.clone().unwrap(), r.ctx.xf.point([0.0; 3])))
            .collect();
        let want = [
            ("row.0.0", [0.0, 0.0, 0.0]),
            ("row.0.1", [1.0, 0.0, 0.0]),
            ("row.1.0", [0.0, 1.0, 0.0]),
            ("row.1.1", [1.0, 1.0, 0.0]),
        ];
        assert_eq!(got.len(), 4);
        for ((name, p), (wn, wp)) in got.iter().zip(want) {
            assert_eq!(name, wn);
            assert!(close(*p, wp), "{name}: {p:?}");
        }
        let runs = all_runs("xform -a 2 -a 2 b.rad");
        let names: Vec<_> = runs.iter().map(|r| r.ctx.prefix.clone().unwrap()).collect();
        assert_eq!(names, ["a0.0", "a0.1", "a1.0", "a1.1"]);
    }

    #[test]
    fn options_and_errors() {
        let r = &all_runs("xform -m red -m blue -n a -n b -I -mz x.rad y.rad")[0];
        assert_eq!(r.ctx.newmod.as_deref(), Some("red"));
        assert_eq!(r.ctx.prefix.as_deref(), Some("a.b"));
        assert!(
            r.ctx.invert && !r.ctx.reverse,
            "mirror and -I cancel for vertex order"
        );
        assert_eq!(r.files, ["x.rad", "y.rad"]);
        let err = |c: &str| match for_each_run::<()>(&sv(c), &test_argfile, &mut |_| Ok(())) {
            Err(RunError::Args(m)) => m,
            other => panic!("{c}: {other:?}"),
        };
        assert!(err("xform -t 1 0 0 -n x f.rad").contains("must come before"));
        assert!(all_runs("xform -t 1 0 0")[0].files.is_empty(), "reads standard input");
        assert!(err("xform -a 0 f.rad").contains("missing count"));
        assert!(err("xform -a 1000 -a 1001 f.rad").contains("too large"));
        assert!(err("xform -f nope.txt").contains("cannot open argument file 'nope.txt'"));
        assert!(err("xform -f empty.txt").contains("empty argument file"));
        assert!(err("xform -f").contains("missing file for -f"));
        assert!(err("xform -f - b.rad").contains("standard input"));
        assert!(err(&format!("xform{} f.rad", " -a 1".repeat(17))).contains("more than 16"));
        assert!(err("xform -q f.rad").contains("'-q'"));
    }

    #[test]
    fn argument_files_make_one_copy_per_line() {
        let runs = all_runs("xform -m red -f args.txt b.rad");
        let got: Vec<_> = runs
            .iter()
            .map(|r| (r.ctx.prefix.clone().unwrap(), r.ctx.xf.point([1.0, 0.0, 0.0]), r.files.clone(), r.ctx.newmod.clone()))
            .collect();
        assert_eq!(got.len(), 3);
        assert_eq!(got[0].0, "i0");
        assert!(close(got[0].1, [1.0, 0.0, 0.0]));
        assert_eq!(got[0].2, ["b.rad"]);
        // `-n row` on the line is renamed row.1; -t then -rz 90: (1,1,0) -> (-1,1,0).
        assert_eq!(got[1].0, "row.1");
        assert!(close(got[1].1, [-1.0, 1.0, 0.0]), "{:?}", got[1].1);
        assert_eq!(got[2].0, "i2");
        assert!(close(got[2].1, [2.0, 0.0, 0.0]));
        assert_eq!(got[2].2, ["q.rad", "b.rad"]);
        assert!(got.iter().all(|g| g.3.as_deref() == Some("red")));
    }

    #[test]
    fn nested_contexts_compose() {
        let inner = all_runs("xform -n in -m im -t 1 0 0 f")[0].ctx.clone();
        let outer = all_runs("xform -n out -m om -rz 90 -mx f")[0].ctx.clone();
        let c = inner.within(&outer);
        assert_eq!(c.name("p"), "out.in.p");
        assert_eq!(c.newmod.as_deref(), Some("om"));
        assert!(c.reverse);
        // (0,0,0) -> (1,0,0) -> rz90 (0,1,0) -> mx (0,1,0).
        assert!(close(c.xf.point([0.0; 3]), [0.0, 1.0, 0.0]));
    }

    #[test]
    fn surface_arguments() {
        let ctx = all_runs("xform -I -s 2 -mx f")[0].ctx.clone();
        let mut tri = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        // Mirrored and inverted: vertex order kept, x negated, scaled.
        assert_eq!(ctx.surface(SurfKind::Polygon, &mut tri), SurfKind::Polygon);
        assert_eq!(tri, [0.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0, 2.0, 0.0]);
        let mut ring = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 1.0];
        assert_eq!(ctx.surface(SurfKind::Ring, &mut ring), SurfKind::Ring);
        assert_eq!(ring, [-2.0, 0.0, 0.0, 0.0, 0.0, -2.0, 1.0, 2.0]);
        let mut sph = [1.0, 1.0, 1.0, 3.0];
        assert_eq!(ctx.surface(SurfKind::Sphere, &mut sph), SurfKind::Bubble);
        assert_eq!(sph, [-2.0, 2.0, 2.0, 6.0]);
        let m = all_runs("xform -mx f")[0].ctx.clone();
        let mut tri = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        m.surface(SurfKind::Polygon, &mut tri);
        assert_eq!(tri, [0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!((ctx.transmission(0.81) - 0.9).abs() < 1e-12);
    }
}
