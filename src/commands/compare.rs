//! `skysail compare`: run B against run A, from their folders.

use super::*;
use crate::study::contrast::{self, contrast_of, Missions};

/// `skysail compare`: runs of different missions are refused unless
/// `unpaired` (`--unpaired`) lets them through, unpaired.
pub fn compare(a: &Path, b: &Path, out: Option<&Path>, unpaired: bool, quiet: bool) -> Result<()> {
    let missions = if unpaired {
        Missions::MayDiffer
    } else {
        Missions::Same
    };
    let c = contrast_of(a, b, missions)?;
    let dir = out.map(Path::to_path_buf).unwrap_or_else(|| {
        Path::new("reports")
            .join("compare")
            .join(format!("{}-vs-{}", c.a, c.b))
    });
    refuse_input_as_output(
        &dir,
        &[a.to_path_buf(), b.to_path_buf()],
        "--out",
        "compared run",
        "write the comparison into a folder that is neither run and holds neither",
    )?;
    let staged = report::Staged::begin(&dir)?;
    let json = serde_json::to_string_pretty(&c).context("writing compare.json")?;
    report::write_atomic(&staged.dir().join("compare.json"), json.as_bytes())?;
    report::write_atomic(
        &staged.dir().join("summary.md"),
        contrast::markdown(&c).as_bytes(),
    )?;
    staged.commit()?;
    if !quiet {
        say!("{}", c.verdict);
        say!("  wrote {}", dir.display());
    }
    Ok(())
}
