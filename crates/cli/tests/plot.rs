//! `hexaglide run --plot` end to end: the circle example on the simulator drawn as SVG and as
//! PNG (the format chosen by the extension), and an unsupported extension refused before
//! anything moves; without a font (`HEXAGLIDE_FONT` set to nothing) the figure is drawn
//! without text instead of failing.

mod common;

use common::{hexaglide, root};

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// Size of the figure (`plot::SIZE` in the binary).
const SIZE: (u32, u32) = (1600, 1200);

fn png_size(png: &[u8]) -> (u32, u32) {
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&png[12..16], b"IHDR");
    let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
    (w, h)
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("plot-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Runs the circle example with `--plot out` and checks that it completed.
fn plot_circle(out: &Path) {
    let _ = std::fs::remove_file(out);
    let o = hexaglide(&[
        "run",
        "examples/circle_r100_f1000.ngc",
        "--quiet",
        "--plot",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("completed"), "{stdout}");
}

#[test]
fn svg_of_the_circle() {
    let out = tmp("c.svg");
    plot_circle(&out);
    let svg = std::fs::read_to_string(&out).expect("the SVG was written");
    assert!(svg.len() > 20_000, "{} bytes", svg.len());
    assert!(
        svg.trim_start().starts_with("<svg"),
        "{}",
        &svg[..80.min(svg.len())]
    );
    assert!(svg.trim_end().ends_with("</svg>"), "not closed");
    assert!(
        svg.contains(&format!("width=\"{}\" height=\"{}\"", SIZE.0, SIZE.1)),
        "size"
    );
    // Every element is closed: as many `<` as `>` outside the text.
    assert_eq!(svg.matches('<').count(), svg.matches('>').count());
    // Two paths per view, the contour error and twelve slider series.
    let lines = svg.matches("<polyline").count() + svg.matches("<path").count();
    assert!(lines >= 2 * 2 + 1 + 12, "{lines} line elements");
    // The longest series is decimated: no polyline has more than a few thousand points.
    let most = svg
        .split("<polyline")
        .skip(1)
        .map(|p| {
            p.split("points=\"")
                .nth(1)
                .map_or(0, |s| s.split('"').next().unwrap_or("").split(' ').count())
        })
        .max()
        .unwrap_or(0);
    assert!(most > 100, "the executed path has {most} points");
    assert!(most <= 4001, "a series of {most} points was not decimated");
}

#[test]
fn png_of_the_circle() {
    let out = tmp("c.png");
    plot_circle(&out);
    let png = std::fs::read(&out).expect("the PNG was written");
    assert!(png.len() > 20_000, "{} bytes", png.len());
    assert_eq!(png_size(&png), SIZE);
}

#[test]
fn without_a_font_the_plot_has_no_text() {
    let prog = tmp("short.ngc");
    std::fs::write(
        &prog,
        "G21 G90 G17 G94 G54\nG0 Z5\nG1 X10 Y5 F3000\nG1 X0 Y0\nM2\n",
    )
    .unwrap();
    for name in ["short.svg", "short.png"] {
        let out = tmp(name);
        let _ = std::fs::remove_file(&out);
        let o = Command::new(env!("CARGO_BIN_EXE_hexaglide"))
            .current_dir(root())
            .env("HEXAGLIDE_FONT", "")
            .args([
                "run",
                prog.to_str().unwrap(),
                "--quiet",
                "--plot",
                out.to_str().unwrap(),
            ])
            .output()
            .expect("runs");
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let bytes = std::fs::read(&out).expect("written");
        if name.ends_with(".svg") {
            let svg = String::from_utf8(bytes).unwrap();
            assert!(!svg.contains("<text"), "text without a font");
            assert!(svg.matches("<polyline").count() + svg.matches("<path").count() >= 17);
        } else {
            assert_eq!(png_size(&bytes), SIZE);
        }
    }
}

#[test]
fn unsupported_format_is_refused_before_motion() {
    let out = tmp("c.pdf");
    let t0 = Instant::now();
    let o = hexaglide(&[
        "run",
        "examples/circle_r100_f1000.ngc",
        "--quiet",
        "--plot",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(".svg or .png"), "{stderr}");
    assert!(!out.exists());
    assert!(String::from_utf8_lossy(&o.stdout).is_empty(), "it machined");
    assert!(
        t0.elapsed() < Duration::from_secs(5),
        "it ran the program first"
    );
}
