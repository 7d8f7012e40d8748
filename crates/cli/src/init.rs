//! `oddflow run --init FILE [--frame K]`: a run that starts from a frame of an
//! extended-XYZ file, oddflow's own trajectory or snapshot or a user's, instead of the
//! seed's packing.
//!
//! A frame needs `Lattice=` (the cell; its third vector along z) and `Properties=` with
//! `pos:R:3` (or `:2`) and `radius:R:1`; `Origin=` (the cell's lower corner) is read when
//! present, else 0. N comes from the frame and φ = Σπr²/|a1 × a2| from its radii and
//! cell. Refused by name, with nothing written: a file that cannot be read, a frame index
//! outside the file, a frame cut short or whose numbers do not parse, a missing key or
//! column, radii other than oddflow's mixture (radii 1 and 1.4 in the numbers
//! `oddflow_runner::species(N)` gives, equal areal fractions; in any order), particles
//! more than 100 cells away, a cell that the flow's boundary cannot take, and (when the run starts)
//! particles overlapping by more than 0.1 a.

use anyhow::{Context, bail};
use oddflow_runner::{Initial, LARGE_RADIUS};
use std::path::Path;

/// Most bytes of an `--init` file read.
const FILE_MAX: u64 = 2 << 30;

/// One frame of the file: the cell, the origin and per particle its centre and radius.
pub(crate) struct Frame {
    pub(crate) basis: [[f64; 2]; 2],
    pub(crate) origin: [f64; 2],
    pub(crate) positions: Vec<[f64; 2]>,
    pub(crate) radii: Vec<f64>,
    /// The frame's text, as written in the file.
    pub(crate) text: String,
}

/// Frame `k` of `path` (negative: counted from the end, −1 the last, as ASE does).
pub(crate) fn read_frame(path: &Path, k: i64) -> anyhow::Result<Frame> {
    let flag = || format!("--init {}", path.display());
    let size = std::fs::metadata(path)
        .with_context(|| format!("{}: cannot be read", flag()))?
        .len();
    anyhow::ensure!(
        size <= FILE_MAX,
        "{}: {size} bytes; allowed: at most {FILE_MAX}",
        flag()
    );
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot be read", flag()))?;
    let text =
        String::from_utf8(bytes).map_err(|_| anyhow::anyhow!("{}: not text (UTF-8)", flag()))?;
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let mut starts = Vec::new();
    let mut at = 0usize;
    while at < lines.len() {
        if lines[at].trim().is_empty() {
            at += 1;
            continue;
        }
        let n: usize = lines[at].trim().parse().map_err(|_| {
            anyhow::anyhow!(
                "{}: line {} should be a particle count, is {:?}",
                flag(),
                at + 1,
                clip(lines[at])
            )
        })?;
        anyhow::ensure!(
            n <= 200_000 && at + 2 + n <= lines.len(),
            "{}: frame {} at line {} announces {n} particles but is cut short (or has more than 200000)",
            flag(),
            starts.len(),
            at + 1
        );
        starts.push((at, n));
        at += 2 + n;
    }
    let count = starts.len() as i64;
    anyhow::ensure!(count > 0, "{}: holds no frame", flag());
    let index = if k < 0 { count + k } else { k };
    if !(0..count).contains(&index) {
        bail!(
            "--frame = {k}: the file holds {count} frames; allowed range is [{}, {}]",
            -count,
            count - 1
        );
    }
    let (start, n) = starts[index as usize];
    let frame_lines = &lines[start..start + 2 + n];
    parse(frame_lines, n)
        .with_context(|| format!("{}, frame {index} (line {})", flag(), start + 1))
        .map(|mut f| {
            f.text = frame_lines.concat();
            f
        })
}

fn clip(line: &str) -> String {
    line.trim_end().chars().take(60).collect()
}

/// The numbers of `key="…"` in a comment line.
fn quoted(head: &str, key: &str) -> anyhow::Result<Option<Vec<f64>>> {
    let Some(at) = find_key(head, key) else {
        return Ok(None);
    };
    let rest = &head[at + key.len() + 1..];
    let rest = rest
        .strip_prefix('"')
        .ok_or_else(|| anyhow::anyhow!("{key}= must be a quoted list of numbers"))?;
    let end = rest
        .find('"')
        .ok_or_else(|| anyhow::anyhow!("{key}= is not closed by a quote"))?;
    rest[..end]
        .split_whitespace()
        .map(|t| {
            t.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| anyhow::anyhow!("{key}= holds {t:?}, not a finite number"))
        })
        .collect::<anyhow::Result<Vec<f64>>>()
        .map(Some)
}

/// Where ` key=` (or `key=` at the start) begins, keys compared without case as
/// extended XYZ allows.
fn find_key(head: &str, key: &str) -> Option<usize> {
    let lower = head.to_ascii_lowercase();
    let want = format!("{}=", key.to_ascii_lowercase());
    let mut from = 0;
    while let Some(p) = lower[from..].find(&want) {
        let at = from + p;
        if at == 0 || lower.as_bytes()[at - 1] == b' ' {
            return Some(at);
        }
        from = at + 1;
    }
    None
}

/// The columns of `pos` and `radius` in `Properties=name:type:count:…`, and the width of
/// a particle line.
fn columns(head: &str) -> anyhow::Result<(usize, usize, usize, usize)> {
    let at = find_key(head, "Properties")
        .ok_or_else(|| anyhow::anyhow!("the comment line has no Properties="))?;
    let spec = head[at + "Properties=".len()..]
        .split_whitespace()
        .next()
        .unwrap_or("");
    let parts: Vec<&str> = spec.split(':').collect();
    anyhow::ensure!(
        parts.len() % 3 == 0 && !parts.is_empty(),
        "Properties={spec} is not a list of name:type:count"
    );
    let (mut col, mut pos, mut radius) = (0usize, None, None);
    for p in parts.chunks(3) {
        let count: usize = p[2]
            .parse()
            .ok()
            .filter(|&c| (1..=9).contains(&c))
            .ok_or_else(|| {
                anyhow::anyhow!("Properties: count {:?} of {} is not 1 … 9", p[2], p[0])
            })?;
        match (p[0].to_ascii_lowercase().as_str(), p[1], count) {
            ("pos", "R", 2 | 3) => pos = Some((col, count)),
            ("pos", ..) => bail!("Properties: pos must be R:3 or R:2"),
            ("radius", "R", 1) => radius = Some(col),
            ("radius", ..) => bail!("Properties: radius must be R:1"),
            _ => {}
        }
        col += count;
    }
    let (pos, dims) = pos.ok_or_else(|| anyhow::anyhow!("Properties has no pos column"))?;
    let radius = radius.ok_or_else(|| {
        anyhow::anyhow!(
            "Properties has no radius column (oddflow's particles have radii 1 and 1.4)"
        )
    })?;
    Ok((pos, dims, radius, col))
}

fn parse(lines: &[&str], n: usize) -> anyhow::Result<Frame> {
    let head = lines[1];
    let lattice = quoted(head, "Lattice")?
        .ok_or_else(|| anyhow::anyhow!("the comment line has no Lattice= (the cell)"))?;
    anyhow::ensure!(
        lattice.len() == 9,
        "Lattice= holds {} numbers; allowed: 9 (three cell vectors)",
        lattice.len()
    );
    anyhow::ensure!(
        lattice[2] == 0.0 && lattice[5] == 0.0 && lattice[6] == 0.0 && lattice[7] == 0.0,
        "Lattice: the cell must be two vectors in the xy plane and a third along z"
    );
    let origin = match quoted(head, "Origin")? {
        None => [0.0, 0.0],
        Some(o) if o.len() == 3 => [o[0], o[1]],
        Some(o) => bail!("Origin= holds {} numbers; allowed: 3", o.len()),
    };
    let (pos, dims, radius, width) = columns(head)?;
    let mut positions = Vec::with_capacity(n);
    let mut radii = Vec::with_capacity(n);
    for (k, line) in lines[2..].iter().enumerate() {
        let t: Vec<&str> = line.split_whitespace().collect();
        anyhow::ensure!(
            t.len() == width,
            "particle {} has {} columns; Properties says {width}",
            k + 1,
            t.len()
        );
        let num = |c: usize| -> anyhow::Result<f64> {
            t[c].parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    anyhow::anyhow!("particle {}: {:?} is not a finite number", k + 1, t[c])
                })
        };
        positions.push([num(pos)?, num(pos + 1)?]);
        if dims == 3 {
            anyhow::ensure!(num(pos + 2)? == 0.0, "particle {}: z must be 0", k + 1);
        }
        radii.push(num(radius)?);
    }
    Ok(Frame {
        basis: [[lattice[0], lattice[1]], [lattice[3], lattice[4]]],
        origin,
        positions,
        radii,
        text: String::new(),
    })
}

impl Frame {
    /// φ = Σπr²/|a1 × a2|.
    pub(crate) fn phi(&self) -> f64 {
        let [a1, a2] = self.basis;
        let area = (a1[0] * a2[1] - a1[1] * a2[0]).abs();
        self.radii
            .iter()
            .map(|r| std::f64::consts::PI * r * r)
            .sum::<f64>()
            / area
    }

    /// The configuration in the runner's order of radii ([`oddflow_runner::radii`]):
    /// the frame's particles of each size in their order, the centres taken from the
    /// cell's centre. Radii other than oddflow's two, or in other numbers, are refused.
    pub(crate) fn initial(&self, source: String) -> anyhow::Result<Initial> {
        let n = self.radii.len();
        let want = oddflow_runner::radii(n);
        let size = |r: f64| -> anyhow::Result<bool> {
            if r == 1.0 {
                Ok(false)
            } else if r == LARGE_RADIUS {
                Ok(true)
            } else {
                bail!("radius {r}: oddflow's particles have radius 1 or {LARGE_RADIUS}")
            }
        };
        let mut small = Vec::new();
        let mut large = Vec::new();
        for (k, &r) in self.radii.iter().enumerate() {
            let l = size(r).with_context(|| format!("particle {}", k + 1))?;
            if l { large.push(k) } else { small.push(k) }
        }
        let want_large = want.iter().filter(|&&r| r == LARGE_RADIUS).count();
        anyhow::ensure!(
            large.len() == want_large,
            "{} large and {} small particles; oddflow's N = {n} has {want_large} large and {} small",
            large.len(),
            small.len(),
            n - want_large
        );
        let [a1, a2] = self.basis;
        // the cell's centre first, so that an origin at minus half the cell (oddflow's
        // own) gives back the positions bit for bit
        let centre = [
            self.origin[0] + 0.5 * (a1[0] + a2[0]),
            self.origin[1] + 0.5 * (a1[1] + a2[1]),
        ];
        let reach = 100.0 * (a1[0].hypot(a1[1]) + a2[0].hypot(a2[1]));
        for (k, p) in self.positions.iter().enumerate() {
            let d = (p[0] - centre[0]).hypot(p[1] - centre[1]);
            anyhow::ensure!(
                d <= reach,
                "particle {} at ({}, {}) lies more than 100 cells from the cell",
                k + 1,
                p[0],
                p[1]
            );
        }
        let (mut s, mut l) = (small.into_iter(), large.into_iter());
        let positions = want
            .iter()
            .map(|&r| {
                let k = if r == LARGE_RADIUS {
                    l.next()
                } else {
                    s.next()
                };
                let p = self.positions[k.expect("counts checked")];
                [p[0] - centre[0], p[1] - centre[1]]
            })
            .collect();
        Ok(Initial {
            positions,
            basis: self.basis,
            source,
        })
    }
}
