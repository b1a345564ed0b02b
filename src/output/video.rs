//! Animations of 8-bit frames: looping GIFs (pure Rust) and H.264 MP4s
//! (through an external `ffmpeg`).
//!
//! Both take `width` x `height` frames (row 0 at the top) from an iterator,
//! one at a time, so a long sequence never has to fit in memory, and play
//! them at `fps` frames per second. Every frame must hold exactly
//! `width` x `height` pixels; an empty sequence is an error.
//!
//! [`write_gif`] quantises each frame to its own 256-colour palette
//! (NeuQuant, deterministic) and loops forever. GIF delays are whole
//! hundredths of a second, at least 2 (browsers slow shorter ones down), so
//! the rate is rounded: 24 fps plays at 25, anything above 50 at 50.
//! The file is written atomically; `-` writes to standard output.
//!
//! [`write_mp4`] pipes raw RGB24 frames to
//! `ffmpeg ... -c:v libx264 -pix_fmt yuv420p -crf 18 -movflags +faststart`,
//! padding odd sizes to even (yuv420p needs that) with black, into a
//! temporary file beside the destination that is renamed over it only when
//! ffmpeg succeeds. The program is `ffmpeg` from `PATH`, or the one named by
//! the environment variable `SLOWLIGHT_FFMPEG`.

use super::atomic::write_atomic;
use super::OutputError;
use image::codecs::gif::{GifEncoder, Repeat};
use std::ffi::OsStr;
use std::io::{self, Read, Write};
use std::path::Path;
use std::process::{Command, Stdio};

/// Environment variable naming the ffmpeg program to run instead of `ffmpeg`.
pub const FFMPEG_ENV: &str = "SLOWLIGHT_FFMPEG";

fn check_args(path: &Path, width: u32, height: u32, fps: f32, max: u32) -> Result<(), OutputError> {
    if width == 0 || height == 0 || width > max || height > max {
        return Err(OutputError::format(
            path,
            format!("an animation of {width}x{height} pixels is not possible (1..={max} per side)"),
        ));
    }
    if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
        return Err(OutputError::format(
            path,
            format!("frame rate {fps} is not in (0, 1000] frames per second"),
        ));
    }
    Ok(())
}

fn size_error(index: usize, len: usize, width: u32, height: u32) -> String {
    format!(
        "frame {index} has {len} pixels, but a {width}x{height} frame needs {}",
        width as usize * height as usize
    )
}

/// Writes `frames` as an endlessly looping GIF animation.
pub fn write_gif(
    path: &Path,
    frames: impl Iterator<Item = Vec<[u8; 3]>>,
    width: u32,
    height: u32,
    fps: f32,
) -> Result<(), OutputError> {
    check_args(path, width, height, fps, u16::MAX as u32)?;
    let centis = (100.0 / fps).round().clamp(2.0, u16::MAX as f32) as u32;
    let delay = image::Delay::from_numer_denom_ms(centis * 10, 1);
    let n = width as usize * height as usize;
    write_atomic(path, |w| {
        let mut enc = GifEncoder::new_with_speed(w, 10);
        enc.set_repeat(Repeat::Infinite).map_err(io::Error::other)?;
        let mut count = 0;
        for (i, frame) in frames.enumerate() {
            if frame.len() != n {
                let msg = size_error(i, frame.len(), width, height);
                return Err(io::Error::new(io::ErrorKind::InvalidInput, msg));
            }
            let rgba: Vec<u8> = frame.iter().flat_map(|p| [p[0], p[1], p[2], 255]).collect();
            let buf = image::RgbaImage::from_raw(width, height, rgba)
                .ok_or_else(|| io::Error::other("RGBA buffer size"))?;
            enc.encode_frame(image::Frame::from_parts(buf, 0, 0, delay))
                .map_err(io::Error::other)?;
            count += 1;
        }
        if count == 0 {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "no frames to write",
            ));
        }
        Ok(()) // dropping the encoder writes the GIF trailer
    })
}

/// Writes `frames` as an H.264 MP4 video with ffmpeg.
pub fn write_mp4(
    path: &Path,
    frames: impl Iterator<Item = Vec<[u8; 3]>>,
    width: u32,
    height: u32,
    fps: f32,
) -> Result<(), OutputError> {
    match std::env::var_os(FFMPEG_ENV) {
        Some(p) => encode_mp4(path, frames, width, height, fps, Command::new(&p), Some(&p)),
        None => encode_mp4(
            path,
            frames,
            width,
            height,
            fps,
            Command::new("ffmpeg"),
            None,
        ),
    }
}

/// [`write_mp4`] with the ffmpeg command given; `from_env` is the value of
/// [`FFMPEG_ENV`] it came from, if any (for the error message).
fn encode_mp4(
    path: &Path,
    mut frames: impl Iterator<Item = Vec<[u8; 3]>>,
    width: u32,
    height: u32,
    fps: f32,
    mut cmd: Command,
    from_env: Option<&OsStr>,
) -> Result<(), OutputError> {
    if path.as_os_str() == "-" {
        return Err(OutputError::format(
            path,
            "an .mp4 cannot be streamed to standard output; give a file name",
        ));
    }
    check_args(path, width, height, fps, 16384)?;
    let n = width as usize * height as usize;
    let first = frames
        .next()
        .ok_or_else(|| OutputError::format(path, "no frames to write"))?;
    if first.len() != n {
        return Err(OutputError::format(
            path,
            size_error(0, first.len(), width, height),
        ));
    }

    let tmp = super::atomic::temp_beside(path)?;
    cmd.args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo"])
        .args(["-pix_fmt", "rgb24", "-s", &format!("{width}x{height}")])
        .args(["-r", &fps.to_string(), "-i", "-"]);
    if width % 2 == 1 || height % 2 == 1 {
        cmd.args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"]);
    }
    cmd.args(["-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "18"])
        .args(["-movflags", "+faststart", "-f", "mp4"])
        .arg(tmp.path())
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let mut child = match cmd.spawn() {
        Ok(c) => c,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            let msg = match from_env {
                Some(p) => format!(
                    "writing .mp4 needs ffmpeg, but {FFMPEG_ENV}={} was not found",
                    p.to_string_lossy()
                ),
                None => "writing .mp4 needs ffmpeg, which was not found on PATH; install it \
                         (scripts/setup-system.sh ffmpeg, or apt-get install ffmpeg) or write a .gif instead"
                    .to_string(),
            };
            return Err(OutputError::format(path, msg));
        }
        Err(e) => {
            return Err(OutputError::format(path, format!("cannot run ffmpeg: {e}")));
        }
    };
    // Drain stderr concurrently so a chatty ffmpeg cannot block on it.
    let mut stderr = child.stderr.take().expect("stderr is piped");
    let reader = std::thread::spawn(move || {
        let mut buf = Vec::new();
        let _ = stderr.read_to_end(&mut buf);
        buf
    });
    let mut stdin = child.stdin.take().expect("stdin is piped");
    let (mut bad_frame, mut stopped_at) = (None, None);
    for (i, frame) in std::iter::once(first).chain(frames).enumerate() {
        if frame.len() != n {
            bad_frame = Some(size_error(i, frame.len(), width, height));
            let _ = child.kill();
            break;
        }
        if stdin.write_all(frame.as_flattened()).is_err() {
            stopped_at = Some(i); // ffmpeg quit; its status and log say why
            break;
        }
    }
    drop(stdin); // end of input
    let status = child.wait();
    let log = String::from_utf8_lossy(&reader.join().unwrap_or_default()).into_owned();
    if let Some(msg) = bad_frame {
        return Err(OutputError::format(path, msg));
    }
    let msg = match (status, stopped_at) {
        (Ok(s), None) if s.success() => None,
        (Ok(s), Some(i)) if s.success() => Some(format!(
            "ffmpeg stopped reading at frame {i}: {}",
            tail(&log)
        )),
        (Ok(s), _) => Some(format!("ffmpeg failed ({s}): {}", tail(&log))),
        (Err(e), _) => Some(format!("waiting for ffmpeg: {e}")),
    };
    if let Some(msg) = msg {
        return Err(OutputError::format(path, msg));
    }
    tmp.persist(path)
        .map_err(|e| OutputError::io(path, e.error))?;
    Ok(())
}

/// The last few lines of ffmpeg's log, on one line.
fn tail(log: &str) -> String {
    let lines: Vec<&str> = log
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let t = lines[lines.len().saturating_sub(5)..].join(" | ");
    if t.is_empty() {
        "no error output".to_string()
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::AnimationDecoder;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// Three frames, each half one colour and half another.
    fn frames(w: u32, h: u32) -> Vec<Vec<[u8; 3]>> {
        let cols = [
            ([200, 30, 30], [20, 20, 20]),
            ([30, 200, 30], [240, 240, 240]),
            ([30, 30, 200], [90, 90, 90]),
        ];
        cols.iter()
            .map(|&(a, b)| {
                (0..w * h)
                    .map(|i| if i % w < w / 2 { a } else { b })
                    .collect()
            })
            .collect()
    }

    fn close(a: [u8; 3], b: [u8; 3], tol: u8) -> bool {
        (0..3).all(|k| a[k].abs_diff(b[k]) <= tol)
    }

    #[test]
    fn gif_round_trip_loops_with_rounded_delay() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.gif");
        let fr = frames(16, 10);
        write_gif(&p, fr.clone().into_iter(), 16, 10, 24.0).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        // Netscape looping extension with loop count 0 = forever.
        let at = bytes
            .windows(11)
            .position(|w| w == b"NETSCAPE2.0")
            .expect("loop extension");
        assert_eq!(&bytes[at + 11..at + 16], [3, 1, 0, 0, 0]);
        let dec = image::codecs::gif::GifDecoder::new(io::Cursor::new(bytes)).unwrap();
        let got = dec.into_frames().collect_frames().unwrap();
        assert_eq!(got.len(), 3);
        for (g, want) in got.iter().zip(&fr) {
            assert_eq!(g.delay().numer_denom_ms(), (40, 1), "100/24 rounds to 4 cs");
            let buf = g.buffer();
            assert_eq!(buf.dimensions(), (16, 10));
            for (px, w) in buf.pixels().zip(want) {
                assert!(close([px[0], px[1], px[2]], *w, 8), "{px:?} vs {w:?}");
            }
        }
        assert_eq!(entries(dir.path()), ["a.gif"]);
    }

    #[test]
    fn gif_rejects_bad_input_without_leaving_files() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("b.gif");
        let mut fr = frames(4, 4);
        fr[1].pop();
        let e = write_gif(&p, fr.into_iter(), 4, 4, 10.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.ends_with("frame 1 has 15 pixels, but a 4x4 frame needs 16"),
            "{e}"
        );
        let e = write_gif(&p, std::iter::empty(), 4, 4, 10.0)
            .unwrap_err()
            .to_string();
        assert!(e.ends_with("no frames to write"), "{e}");
        let e = write_gif(&p, frames(4, 4).into_iter(), 4, 4, 0.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("frame rate 0 is not in"), "{e}");
        let e = write_gif(&p, std::iter::empty(), 70000, 4, 10.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("70000x4"), "{e}");
        assert!(entries(dir.path()).is_empty());
    }

    #[test]
    fn mp4_without_ffmpeg_says_how_to_get_it() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.mp4");
        let empty = tempfile::tempdir().unwrap();
        let mut cmd = Command::new("ffmpeg");
        cmd.env("PATH", empty.path()); // Command searches the child's PATH
        let e = encode_mp4(&p, frames(4, 4).into_iter(), 4, 4, 10.0, cmd, None)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            format!(
                "{}: writing .mp4 needs ffmpeg, which was not found on PATH; install it \
                 (scripts/setup-system.sh ffmpeg, or apt-get install ffmpeg) or write a .gif instead",
                p.display()
            )
        );
        let missing = OsStr::new("/nonexistent/ffmpeg");
        let e = encode_mp4(
            &p,
            frames(4, 4).into_iter(),
            4,
            4,
            10.0,
            Command::new(missing),
            Some(missing),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.ends_with("SLOWLIGHT_FFMPEG=/nonexistent/ffmpeg was not found"),
            "{e}"
        );
        assert!(entries(dir.path()).is_empty(), "no temporary left");
        let e = write_mp4(Path::new("-"), frames(4, 4).into_iter(), 4, 4, 10.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("standard output"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn mp4_failure_reports_ffmpeg_log_and_removes_temporary() {
        // A stand-in "ffmpeg" that reads a little, complains and fails
        // (run through sh: executing a just-written file can hit ETXTBSY).
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("d.mp4");
        let mut fake = Command::new("sh");
        fake.args([
            "-c",
            "head -c 10 >/dev/null; echo 'Unknown encoder libx264' >&2; exit 1",
            "sh",
        ]);
        let e = encode_mp4(&p, frames(64, 64).into_iter(), 64, 64, 10.0, fake, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(&format!("{}: ffmpeg failed", p.display())),
            "{e}"
        );
        assert!(e.ends_with(": Unknown encoder libx264"), "{e}");
        assert!(entries(dir.path()).is_empty());

        // Exiting "successfully" without reading everything is a failure too.
        let mut quitter = Command::new("sh");
        quitter.args(["-c", "head -c 10 >/dev/null", "sh"]);
        let big = frames(200, 200).into_iter(); // frames beyond a pipe buffer
        let e = encode_mp4(&p, big, 200, 200, 10.0, quitter, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains(": ffmpeg stopped reading at frame "), "{e}");
        assert!(entries(dir.path()).is_empty());

        let mut fr = frames(4, 4);
        fr[2].push([0; 3]);
        let mut reader = Command::new("sh");
        reader.args(["-c", "cat >/dev/null", "sh"]); // reads everything, ignores the arguments
        let e = encode_mp4(&p, fr.into_iter(), 4, 4, 10.0, reader, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.ends_with("frame 2 has 17 pixels, but a 4x4 frame needs 16"),
            "{e}"
        );
        assert!(entries(dir.path()).is_empty());
    }

    /// Runs only where ffmpeg is installed (scripts/setup-system.sh ffmpeg).
    #[test]
    fn mp4_with_ffmpeg_decodes_back_with_even_padding() {
        let have = |prog: &str| {
            Command::new(prog)
                .arg("-version")
                .stdout(Stdio::null())
                .status()
                .is_ok()
        };
        if !(have("ffmpeg") && have("ffprobe")) {
            eprintln!("skipped: ffmpeg/ffprobe not on PATH");
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("e.mp4");
        let (w, h) = (33, 20); // odd width: padded to 34
        write_mp4(&p, frames(w, h).into_iter(), w, h, 12.5).unwrap();
        assert_eq!(entries(dir.path()), ["e.mp4"]);
        let probe = Command::new("ffprobe")
            .args(["-v", "error", "-select_streams", "v:0", "-count_frames"])
            .args([
                "-show_entries",
                "stream=codec_name,width,height,pix_fmt,nb_read_frames,r_frame_rate",
            ])
            .args(["-of", "default=noprint_wrappers=1"])
            .arg(&p)
            .output()
            .unwrap();
        let info = String::from_utf8_lossy(&probe.stdout);
        for want in [
            "codec_name=h264",
            "width=34",
            "height=20",
            "pix_fmt=yuv420p",
            "r_frame_rate=25/2",
            "nb_read_frames=3",
        ] {
            assert!(info.lines().any(|l| l == want), "{want} missing in\n{info}");
        }
        let raw = Command::new("ffmpeg")
            .args(["-v", "error", "-i"])
            .arg(&p)
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24", "-"])
            .output()
            .unwrap()
            .stdout;
        assert_eq!(raw.len(), 3 * 34 * 20 * 3);
        for (k, want) in frames(w, h).iter().enumerate() {
            // Sample away from the colour edge, where 4:2:0 chroma blurs.
            for (x, y) in [(3usize, 10usize), (28, 10)] {
                let o = ((k * 20 + y) * 34 + x) * 3;
                let got = [raw[o], raw[o + 1], raw[o + 2]];
                assert!(
                    close(got, want[y * w as usize + x], 12),
                    "frame {k} ({x},{y}): {got:?}"
                );
            }
        }
    }
}
