//! `skysail report`: a finished run's figures and page rendered again from
//! its data files.

use super::*;

/// `skysail report DIR`: re-renders figures and page from a finished run.
pub fn report_dir(dir: &Path) -> Result<()> {
    // Re-rendered as a transaction too: a copy is rendered and replaces the
    // folder only when every figure and the page succeeded. Staged first,
    // so that a run killed mid-swap is restored before the folder is read.
    let staged = report::Staged::begin(dir)?;
    if !dir.is_dir() {
        return Err(Error::io(dir, std::io::Error::from(std::io::ErrorKind::NotFound)).into());
    }
    report::data::RunData::load(dir)
        .with_context(|| format!("re-rendering the report in {}", dir.display()))?;
    report::files::copy_tree(dir, staged.dir())?;
    report::render(staged.dir())
        .with_context(|| format!("re-rendering the report in {}", dir.display()))?;
    staged.commit()?;
    say!("wrote {}", dir.join("index.html").display());
    Ok(())
}
