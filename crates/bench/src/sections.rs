//! The one table of bench sections: each section's name (as typed after `--sections`,
//! and the stem of its output files), what it measures (the `--help` text), and whether
//! it runs by default. Parsing, help, the section runner and the file names all read it.

use std::path::{Path, PathBuf};

/// A section of `oddflow bench`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    /// Against the reference code's figures.
    Reference,
    /// The saving of each piece of skipped work.
    Skips,
    /// Time per strain against N.
    Scaling,
    /// One run on 1 and 2 threads.
    Threads,
    /// Cost against error of every integrator and step size.
    Front,
    /// Five seeds at the campaign default against five at the reference.
    Seeds,
    /// Numerical stability cases.
    Stability,
    /// The long runs of the stability section alone.
    Long,
    /// Job claims per second of a store.
    Claims,
}

/// One row of the table.
#[derive(Clone, Copy, Debug)]
pub struct SectionInfo {
    /// The section.
    pub section: Section,
    /// Its name on the command line and the stem of its output files.
    pub name: &'static str,
    /// What it measures.
    pub help: &'static str,
    /// Whether it runs when `--sections` is not given.
    pub default: bool,
}

/// Every section, in the order of the help text.
pub const SECTIONS: [SectionInfo; 9] = [
    row(
        Section::Reference,
        "reference",
        "speed against the reference code's figures",
        true,
    ),
    row(
        Section::Skips,
        "skips",
        "the saving of each piece of skipped work",
        true,
    ),
    row(
        Section::Scaling,
        "scaling",
        "time per strain against N (one process per run)",
        true,
    ),
    row(
        Section::Stability,
        "stability",
        "stiff, jammed and long runs: result or recorded failure",
        true,
    ),
    row(
        Section::Front,
        "front",
        "cost against error of every integrator and step size",
        true,
    ),
    row(
        Section::Long,
        "long",
        "the long runs of the stability section alone",
        false,
    ),
    row(
        Section::Seeds,
        "seeds",
        "five seeds at the campaign default against five at the front's reference setting",
        false,
    ),
    row(
        Section::Threads,
        "threads",
        "one run on 1 and 2 threads: speed-up, efficiency, serial fraction, Amdahl's bound",
        false,
    ),
    row(
        Section::Claims,
        "claims",
        "job claims per second of the store given by --db",
        false,
    ),
];

const fn row(
    section: Section,
    name: &'static str,
    help: &'static str,
    default: bool,
) -> SectionInfo {
    SectionInfo {
        section,
        name,
        help,
        default,
    }
}

impl Section {
    /// The section's row of [`SECTIONS`].
    pub fn info(self) -> &'static SectionInfo {
        SECTIONS
            .iter()
            .find(|r| r.section == self)
            .expect("every section has a row")
    }

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// The section named `name`, or an error that lists the allowed names.
    pub fn parse(name: &str) -> Result<Section, String> {
        SECTIONS
            .iter()
            .find(|r| r.name == name)
            .map(|r| r.section)
            .ok_or_else(|| {
                let allowed: Vec<&str> = SECTIONS.iter().map(|r| r.name).collect();
                format!("unknown value {name:?}; allowed: {}", allowed.join(", "))
            })
    }

    /// The sections that run by default.
    pub fn defaults() -> Vec<Section> {
        SECTIONS
            .iter()
            .filter(|r| r.default)
            .map(|r| r.section)
            .collect()
    }

    /// The output file `<out>/<name><suffix>` (suffix `.csv`, `_runs.csv`, ...).
    pub fn file(self, out: &Path, suffix: &str) -> PathBuf {
        out.join(format!("{}{suffix}", self.name()))
    }

    /// The directory of the section's run output, `<out>/runs/<name>`.
    pub fn runs_dir(self, out: &Path) -> PathBuf {
        out.join("runs").join(self.name())
    }
}

impl std::fmt::Display for Section {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl clap::ValueEnum for Section {
    fn value_variants<'a>() -> &'a [Self] {
        const ALL: [Section; SECTIONS.len()] = {
            let mut all = [Section::Reference; SECTIONS.len()];
            let mut k = 0;
            while k < SECTIONS.len() {
                all[k] = SECTIONS[k].section;
                k += 1;
            }
            all
        };
        &ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        let info = self.info();
        Some(clap::builder::PossibleValue::new(info.name).help(info.help))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum as _;

    #[test]
    fn every_name_parses_back_to_its_section() {
        for r in &SECTIONS {
            assert_eq!(Section::parse(r.name), Ok(r.section));
            assert_eq!(r.section.name(), r.name);
            assert_eq!(r.section.to_string(), r.name);
            assert_eq!(Section::from_str(r.name, false), Ok(r.section));
        }
        let err = Section::parse("fronts").unwrap_err();
        assert!(
            err.contains("\"fronts\"") && err.contains("claims"),
            "{err}"
        );
    }

    #[test]
    fn sections_and_names_appear_once_each() {
        for (a, ra) in SECTIONS.iter().enumerate() {
            for rb in &SECTIONS[a + 1..] {
                assert_ne!(ra.section, rb.section);
                assert_ne!(ra.name, rb.name);
            }
        }
        assert_eq!(Section::value_variants().len(), SECTIONS.len());
        let defaults: Vec<&str> = Section::defaults().iter().map(|s| s.name()).collect();
        assert_eq!(
            defaults,
            ["reference", "skips", "scaling", "stability", "front"]
        );
    }

    #[test]
    fn file_names_follow_the_section_name() {
        let out = Path::new("out");
        assert_eq!(
            Section::Front.file(out, "_runs.csv"),
            out.join("front_runs.csv")
        );
        assert_eq!(Section::Skips.runs_dir(out), out.join("runs").join("skips"));
    }
}
