//! Loaders for tabulated reference solutions shipped in `<repo>/reference/`.
//!
//! * `brio-wu-hlld-N4000-t0.1.txt.gz`: Brio & Wu (1988) MHD shock tube at t = 0.1, computed
//!   with an independent 1-D HLLD + PLM(MC) + SSP-RK2 finite-volume solver (N = 4000 cells on
//!   x ∈ [−0.5, 0.5], γ = 2; `shared/tools/fv1d_hlld.py`). Whitespace-separated, header line
//!   `# x rho p vx vy vz Bx By Bz`, 4000 rows, cell centres. Units: μ0 = 1 (magnetic pressure
//!   B²/2).
//! * `orszag-tang-gizmo-mfm-t0.5-y0.3125/{rho,Bx,By,Berr}_vs_x.csv`: Orszag–Tang vortex cut at
//!   t = 0.5, y = 0.3125 on [0, 1]², digitised from the GIZMO-MFM curves of Hopkins & Raives
//!   (2016, MNRAS 455, 51, fig. 11) as shipped with SWIFT's MHD examples. One quantity per
//!   file, each on its own x grid; comma-separated with one header line (whose unit labels
//!   "cm", "g/cm^3" are digitiser placeholders — values are code units; the `By` file's header
//!   wrongly says "Bx"). Being digitised, these are accurate to a few per cent only: use
//!   tolerances ≥ 5–10 %. `Berr` is log10(h |∇·B| / |B|).
//!
//! The files are compiled into the library ([`embedded`]), so an installed or copied `spmhd`
//! binary finds them wherever it runs (a path baked in at build time breaks as soon as the
//! build tree moves). Setting `SPMHD_REFERENCE_DIR` reads them from that directory instead
//! (to try another reference solution without rebuilding).

use std::io::Read;
use std::path::{Path, PathBuf};

/// A numeric table with named columns; column 0 is the abscissa `x`, sorted ascending.
///
/// This is the in-memory reference table of `spmhd-physics` (distinct from
/// `spmhd_io::table::Table`, which writes result rows to CSV/JSON).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names (column 0 is the abscissa).
    pub columns: Vec<String>,
    /// Column-major data: `data[c][i]` is row `i` of column `c`.
    pub data: Vec<Vec<f64>>,
    /// Where the table came from (path), for messages.
    pub source: String,
}

impl Table {
    /// Build a table from named columns. Rows are sorted by column 0; rows with exactly equal
    /// abscissae (duplicates occur in digitised data) are merged by averaging every column.
    pub fn new(
        columns: Vec<String>,
        data: Vec<Vec<f64>>,
        source: impl Into<String>,
    ) -> Result<Self, String> {
        let source = source.into();
        if columns.is_empty() || columns.len() != data.len() {
            return Err(format!(
                "{source}: {} column names for {} data columns",
                columns.len(),
                data.len()
            ));
        }
        let n = data[0].len();
        if data.iter().any(|c| c.len() != n) {
            return Err(format!("{source}: columns have unequal lengths"));
        }
        if n == 0 {
            return Err(format!("{source}: no data rows"));
        }
        if data.iter().flatten().any(|v| !v.is_finite()) {
            return Err(format!("{source}: non-finite value in table"));
        }
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| data[0][a].total_cmp(&data[0][b]));
        let mut out: Vec<Vec<f64>> = vec![Vec::with_capacity(n); columns.len()];
        let mut i = 0;
        while i < n {
            let mut j = i + 1;
            while j < n && data[0][order[j]] == data[0][order[i]] {
                j += 1;
            }
            for (c, col) in data.iter().enumerate() {
                let mean = order[i..j].iter().map(|&k| col[k]).sum::<f64>() / (j - i) as f64;
                out[c].push(mean);
            }
            i = j;
        }
        Ok(Self {
            columns,
            data: out,
            source,
        })
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.data[0].len()
    }

    /// `true` if the table has no rows (never the case for a successfully built table).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The abscissa column (column 0).
    pub fn x(&self) -> &[f64] {
        &self.data[0]
    }

    /// Index of the named column.
    pub fn col_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The named column's values.
    pub fn col(&self, name: &str) -> Option<&[f64]> {
        self.col_index(name).map(|i| self.data[i].as_slice())
    }

    /// Range `(x_min, x_max)` of the abscissa.
    pub fn x_range(&self) -> (f64, f64) {
        (self.data[0][0], self.data[0][self.len() - 1])
    }

    /// Linear interpolation of column `col` at abscissa `x`; constant extrapolation beyond
    /// the table ends.
    ///
    /// # Panics
    /// If `col` is not a column name (use [`Table::try_interp`] for a fallible version).
    pub fn interp(&self, col: &str, x: f64) -> f64 {
        self.try_interp(col, x).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Fallible [`Table::interp`].
    pub fn try_interp(&self, col: &str, x: f64) -> Result<f64, String> {
        let c = self.col_index(col).ok_or_else(|| {
            format!(
                "{}: no column {col:?} (have {:?})",
                self.source, self.columns
            )
        })?;
        Ok(self.interp_index(c, x))
    }

    /// Linear interpolation of column index `c` at `x` (constant extrapolation).
    pub fn interp_index(&self, c: usize, x: f64) -> f64 {
        let xs = &self.data[0];
        let ys = &self.data[c];
        let n = xs.len();
        if x.is_nan() {
            return f64::NAN;
        }
        if n == 1 || x <= xs[0] {
            return ys[0];
        }
        if x >= xs[n - 1] {
            return ys[n - 1];
        }
        // First index with xs[i] > x; 1 <= i <= n-1 here.
        let i = xs.partition_point(|&v| v <= x);
        let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }

    /// Median of column `col` over rows with `a ≤ x ≤ b` (`None` if no rows or no column).
    pub fn median_in(&self, col: &str, (a, b): (f64, f64)) -> Option<f64> {
        let c = self.col_index(col)?;
        let v: Vec<f64> = self.data[0]
            .iter()
            .zip(&self.data[c])
            .filter(|(x, _)| **x >= a && **x <= b)
            .map(|(_, y)| *y)
            .collect();
        super::median(v)
    }
}

/// Directory holding the reference files on disk: `$SPMHD_REFERENCE_DIR` if set, else the
/// source tree's `reference/` (the loaders use the embedded copies unless the variable is set).
pub fn reference_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("SPMHD_REFERENCE_DIR") {
        return PathBuf::from(d);
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("..")
        .join("reference")
}

/// Reference files compiled into the library, by file name relative to `reference/`.
pub fn embedded(rel: &str) -> Option<&'static [u8]> {
    macro_rules! files {
        ($($f:literal),* $(,)?) => {
            match rel {
                $($f => Some(include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../reference/", $f)).as_slice()),)*
                _ => None,
            }
        };
    }
    files!(
        "brio-wu-hlld-N4000-t0.1.txt.gz",
        "orszag-tang-gizmo-mfm-t0.5-y0.3125/rho_vs_x.csv",
        "orszag-tang-gizmo-mfm-t0.5-y0.3125/Bx_vs_x.csv",
        "orszag-tang-gizmo-mfm-t0.5-y0.3125/By_vs_x.csv",
        "orszag-tang-gizmo-mfm-t0.5-y0.3125/Berr_vs_x.csv",
    )
}

/// Text of the reference file `rel`: from `$SPMHD_REFERENCE_DIR` when set, else the embedded
/// copy. Returns the text and a name for messages.
fn reference_text(rel: &str) -> Result<(String, String), String> {
    if std::env::var_os("SPMHD_REFERENCE_DIR").is_some() {
        let path = reference_dir().join(rel);
        return Ok((read_text(&path)?, path.display().to_string()));
    }
    let bytes = embedded(rel).ok_or_else(|| format!("no reference file {rel} is embedded (set SPMHD_REFERENCE_DIR to a directory holding it)"))?;
    let src = format!("<embedded reference/{rel}>");
    Ok((decode(bytes.to_vec(), &src)?, src))
}

fn read_text(path: &Path) -> Result<String, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    decode(bytes, &path.display().to_string())
}

/// UTF-8 text of `bytes`, gunzipped first when they start with the gzip magic.
fn decode(bytes: Vec<u8>, src: &str) -> Result<String, String> {
    if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut s = String::new();
        flate2::read::GzDecoder::new(bytes.as_slice())
            .read_to_string(&mut s)
            .map_err(|e| format!("cannot gunzip {src}: {e}"))?;
        Ok(s)
    } else {
        String::from_utf8(bytes).map_err(|e| format!("{src} is not UTF-8: {e}"))
    }
}

/// Load a whitespace-separated numeric table (optionally gzip-compressed, detected by magic
/// bytes). Column names come from the last `#` comment line before the data (`# x rho …`);
/// other `#` lines and blank lines are ignored.
pub fn load_whitespace_table(path: &Path) -> Result<Table, String> {
    parse_whitespace_table(&read_text(path)?, path.display().to_string())
}

/// [`load_whitespace_table`] on text already read; `src` names it in messages.
pub fn parse_whitespace_table(text: &str, src: String) -> Result<Table, String> {
    let mut names: Option<Vec<String>> = None;
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        if let Some(h) = line.strip_prefix('#') {
            if cols.is_empty() {
                names = Some(h.split_whitespace().map(str::to_string).collect());
            }
            continue;
        }
        let vals: Result<Vec<f64>, _> = line.split_whitespace().map(str::parse::<f64>).collect();
        let vals = vals.map_err(|e| format!("{src}:{}: {e}", ln + 1))?;
        if cols.is_empty() {
            cols = vec![Vec::new(); vals.len()];
        }
        if vals.len() != cols.len() {
            return Err(format!(
                "{src}:{}: expected {} values, got {}",
                ln + 1,
                cols.len(),
                vals.len()
            ));
        }
        for (c, v) in cols.iter_mut().zip(vals) {
            c.push(v);
        }
    }
    let names = match names {
        Some(n) if n.len() == cols.len() => n,
        _ => (0..cols.len()).map(|i| format!("c{i}")).collect(),
    };
    Table::new(names, cols, src)
}

/// Load a comma-separated numeric table with exactly one header line; `names` replaces the
/// header's column names (the digitised headers carry misleading unit labels).
pub fn load_csv_table(path: &Path, names: &[&str]) -> Result<Table, String> {
    parse_csv_table(&read_text(path)?, path.display().to_string(), names)
}

/// [`load_csv_table`] on text already read; `src` names it in messages.
pub fn parse_csv_table(text: &str, src: String, names: &[&str]) -> Result<Table, String> {
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for (ln, line) in text.lines().enumerate().skip(1) {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let vals: Result<Vec<f64>, _> = line.split(',').map(|v| v.trim().parse::<f64>()).collect();
        let vals = vals.map_err(|e| format!("{src}:{}: {e}", ln + 1))?;
        if vals.len() != names.len() {
            return Err(format!(
                "{src}:{}: expected {} values, got {}",
                ln + 1,
                names.len(),
                vals.len()
            ));
        }
        for (c, v) in cols.iter_mut().zip(vals) {
            c.push(v);
        }
    }
    Table::new(names.iter().map(|s| s.to_string()).collect(), cols, src)
}

// ---------------------------------------------------------------------------------------
// Brio–Wu

/// File name of the Brio–Wu HLLD reference inside [`reference_dir`].
pub const BRIO_WU_FILE: &str = "brio-wu-hlld-N4000-t0.1.txt.gz";
/// Brio–Wu adiabatic index.
pub const BRIO_WU_GAMMA: f64 = 2.0;
/// Time of the Brio–Wu reference solution.
pub const BRIO_WU_TIME: f64 = 0.1;
/// Brio–Wu left state `(ρ, p, vx, vy, vz, Bx, By, Bz)` (μ0 = 1 units), x < 0.
pub const BRIO_WU_LEFT: [f64; 8] = [1.0, 1.0, 0.0, 0.0, 0.0, 0.75, 1.0, 0.0];
/// Brio–Wu right state `(ρ, p, vx, vy, vz, Bx, By, Bz)`, x > 0.
pub const BRIO_WU_RIGHT: [f64; 8] = [0.125, 0.1, 0.0, 0.0, 0.0, 0.75, -1.0, 0.0];

/// Brio–Wu HLLD reference at t = 0.1 (x ∈ [−0.5, 0.5], discontinuity at x0 = 0).
///
/// Columns, exactly as in the file: `x, rho, p, vx, vy, vz, Bx, By, Bz` (4000 rows).
/// The solution is self-similar: to compare at another time `t`, interpolate at
/// `x · 0.1 / t`.
pub fn brio_wu_reference() -> Result<Table, String> {
    let (text, src) = reference_text(BRIO_WU_FILE)?;
    let t = parse_whitespace_table(&text, src)?;
    let want = ["x", "rho", "p", "vx", "vy", "vz", "Bx", "By", "Bz"];
    if t.columns != want {
        return Err(format!(
            "{}: unexpected columns {:?}, expected {want:?}",
            t.source, t.columns
        ));
    }
    Ok(t)
}

/// One constant-state region ("plateau") of the Brio–Wu solution at t = 0.1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrioWuPlateau {
    /// Short name of the region.
    pub name: &'static str,
    /// x-range at t = 0.1 (x ∈ [−0.5, 0.5], x0 = 0) over which the state is constant.
    pub x_range: (f64, f64),
    /// Density.
    pub rho: f64,
    /// Gas pressure.
    pub p: f64,
    /// x-velocity.
    pub vx: f64,
    /// y-velocity.
    pub vy: f64,
    /// y-component of B (Bx = 0.75 everywhere, vz = Bz = 0).
    pub by: f64,
}

impl BrioWuPlateau {
    /// The x-range at time `t` (self-similar scaling x ∝ t, x0 = 0).
    pub fn x_range_at(&self, t: f64) -> (f64, f64) {
        let s = t / BRIO_WU_TIME;
        (self.x_range.0 * s, self.x_range.1 * s)
    }

    /// The x-range shrunk symmetrically by `frac` of its width on each side (e.g. 0.1), to
    /// keep smeared edges of a numerical solution out of a plateau median.
    pub fn inner_range(&self, frac: f64) -> (f64, f64) {
        let w = self.x_range.1 - self.x_range.0;
        (self.x_range.0 + frac * w, self.x_range.1 - frac * w)
    }

    /// Value of a named quantity: `"rho"`, `"p"`, `"vx"`, `"vy"`, `"By"`.
    pub fn value(&self, q: &str) -> Option<f64> {
        match q {
            "rho" => Some(self.rho),
            "p" => Some(self.p),
            "vx" => Some(self.vx),
            "vy" => Some(self.vy),
            "By" => Some(self.by),
            _ => None,
        }
    }
}

/// Relative tolerance of the Brio–Wu plateau test (spmhd-validation.md §3a/§4.5: Phantom at
/// nx = 128 is within 1.5–2.2 % on the left plateaus and 0.1–1 % on the slow-shock plateau).
pub const BRIO_WU_PLATEAU_TOL: f64 = 0.02;

/// Brio–Wu plateau values at t = 0.1 from the HLLD N = 4000 reference
/// (spmhd-validation.md §3a, `[COMPUTED]`; cross-checked by `shared/tools/shock_plateaus.py`).
/// Between "fast rarefaction" and "left of contact" lies the compound wave (slow shock +
/// attached slow rarefaction, −0.034 … −0.007), which has no plateau.
pub const BRIO_WU_PLATEAUS: [BrioWuPlateau; 6] = [
    BrioWuPlateau {
        name: "left state",
        x_range: (-0.5, -0.182),
        rho: 1.0,
        p: 1.0,
        vx: 0.0,
        vy: 0.0,
        by: 1.0,
    },
    BrioWuPlateau {
        name: "after left fast rarefaction",
        x_range: (-0.070, -0.034),
        rho: 0.6765,
        p: 0.4576,
        vx: 0.6363,
        vy: -0.2332,
        by: 0.5852,
    },
    BrioWuPlateau {
        name: "left of contact",
        x_range: (-0.007, 0.051),
        rho: 0.6971,
        p: 0.5158,
        vx: 0.5987,
        vy: -1.5831,
        by: -0.5341,
    },
    BrioWuPlateau {
        name: "right of contact",
        x_range: (0.066, 0.136),
        rho: 0.2353,
        p: 0.5157,
        vx: 0.5986,
        vy: -1.5831,
        by: -0.5341,
    },
    BrioWuPlateau {
        name: "after right slow shock",
        x_range: (0.146, 0.326),
        rho: 0.1170,
        p: 0.0876,
        vx: -0.2400,
        vy: -0.1670,
        by: -0.9024,
    },
    BrioWuPlateau {
        name: "right state",
        x_range: (0.37, 0.5),
        rho: 0.125,
        p: 0.1,
        vx: 0.0,
        vy: 0.0,
        by: -1.0,
    },
];

// ---------------------------------------------------------------------------------------
// Orszag–Tang

/// Directory of the Orszag–Tang GIZMO-MFM cut inside [`reference_dir`].
pub const ORSZAG_TANG_DIR: &str = "orszag-tang-gizmo-mfm-t0.5-y0.3125";
/// Time of the Orszag–Tang cut.
pub const ORSZAG_TANG_TIME: f64 = 0.5;
/// y-position of the Orszag–Tang cut (box [0, 1]²).
pub const ORSZAG_TANG_Y: f64 = 0.3125;

/// Quantity of the Orszag–Tang reference cut.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OrszagTangQuantity {
    /// Density (`rho_vs_x.csv`), column name `"rho"`.
    Rho,
    /// Bx (`Bx_vs_x.csv`), column name `"Bx"`.
    Bx,
    /// By (`By_vs_x.csv`), column name `"By"`.
    By,
    /// log10(h|∇·B|/|B|) (`Berr_vs_x.csv`), column name `"log10_divB_err"`.
    Log10DivBErr,
}

impl OrszagTangQuantity {
    /// All quantities.
    pub const ALL: [OrszagTangQuantity; 4] = [Self::Rho, Self::Bx, Self::By, Self::Log10DivBErr];

    /// File name inside [`ORSZAG_TANG_DIR`].
    pub fn file_name(self) -> &'static str {
        match self {
            Self::Rho => "rho_vs_x.csv",
            Self::Bx => "Bx_vs_x.csv",
            Self::By => "By_vs_x.csv",
            Self::Log10DivBErr => "Berr_vs_x.csv",
        }
    }

    /// Column name of the quantity in the loaded table (column 0 is `"x"`).
    pub fn column(self) -> &'static str {
        match self {
            Self::Rho => "rho",
            Self::Bx => "Bx",
            Self::By => "By",
            Self::Log10DivBErr => "log10_divB_err",
        }
    }
}

/// Orszag–Tang GIZMO-MFM cut at t = 0.5, y = 0.3125 for one quantity: a two-column table
/// `("x", q.column())`, sorted by x, duplicate digitised x merged (averaged).
pub fn orszag_tang_cut(q: OrszagTangQuantity) -> Result<Table, String> {
    let (text, src) = reference_text(&format!("{ORSZAG_TANG_DIR}/{}", q.file_name()))?;
    parse_csv_table(&text, src, &["x", q.column()])
}

/// All four Orszag–Tang cuts.
#[derive(Debug, Clone)]
pub struct OrszagTangReference {
    /// Density.
    pub rho: Table,
    /// Bx.
    pub bx: Table,
    /// By.
    pub by: Table,
    /// log10(h|∇·B|/|B|).
    pub log10_divb_err: Table,
}

/// Load all four Orszag–Tang cuts (see [`orszag_tang_cut`]).
pub fn orszag_tang_reference() -> Result<OrszagTangReference, String> {
    Ok(OrszagTangReference {
        rho: orszag_tang_cut(OrszagTangQuantity::Rho)?,
        bx: orszag_tang_cut(OrszagTangQuantity::Bx)?,
        by: orszag_tang_cut(OrszagTangQuantity::By)?,
        log10_divb_err: orszag_tang_cut(OrszagTangQuantity::Log10DivBErr)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The embedded copies are the repository's files byte for byte (a stale or missing
    /// embedding would silently change every Brio–Wu and Orszag–Tang figure).
    #[test]
    fn embedded_references_match_the_source_tree() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reference");
        let mut rels = vec![BRIO_WU_FILE.to_string()];
        rels.extend(OrszagTangQuantity::ALL.iter().map(|q| format!("{ORSZAG_TANG_DIR}/{}", q.file_name())));
        for rel in rels {
            let disk = std::fs::read(dir.join(&rel)).unwrap();
            assert_eq!(embedded(&rel).unwrap_or_else(|| panic!("{rel} not embedded")), disk.as_slice(), "{rel}");
        }
        assert!(embedded("nope.txt").is_none());
    }

    #[test]
    fn analytic_reference_brio_wu_loads() {
        let t = brio_wu_reference().expect("Brio-Wu reference must be in <repo>/reference");
        assert_eq!(t.len(), 4000);
        let (a, b) = t.x_range();
        assert!((a + 0.499875).abs() < 1e-12 && (b - 0.499875).abs() < 1e-12);
        // Far field equals the initial states exactly (waves have not reached |x| > 0.4).
        for (k, name) in ["rho", "p", "vx", "vy", "vz", "Bx", "By", "Bz"]
            .iter()
            .enumerate()
        {
            assert_eq!(t.interp(name, -0.49), BRIO_WU_LEFT[k], "{name}");
            assert_eq!(t.interp(name, 0.49), BRIO_WU_RIGHT[k], "{name}");
        }
        // Interpolation halfway between two cell centres is the mean.
        let x = t.x();
        let xm = 0.5 * (x[1000] + x[1001]);
        let expect = 0.5 * (t.col("rho").unwrap()[1000] + t.col("rho").unwrap()[1001]);
        assert!((t.interp("rho", xm) - expect).abs() < 1e-14);
        assert!(t.try_interp("nope", 0.0).is_err());
    }

    #[test]
    fn analytic_reference_brio_wu_plateaus_consistent() {
        // The plateau constants (4 decimals) must agree with the medians of the shipped
        // table over the inner 80 % of each range. Tolerance 3e-4 absolute: rounding to 4
        // decimals (5e-5) plus the different median window used for the §3a table
        // (shock_plateaus.py medians differ from the constants by up to 2e-4, e.g. vx 0.63650
        // vs 0.6363). This is ≪ the 2 % plateau-test tolerance.
        let t = brio_wu_reference().unwrap();
        for pl in BRIO_WU_PLATEAUS {
            for q in ["rho", "p", "vx", "vy", "By"] {
                let m = t.median_in(q, pl.inner_range(0.1)).unwrap();
                let e = pl.value(q).unwrap();
                let tol = 3e-4;
                assert!(
                    (m - e).abs() <= tol,
                    "{} {q}: table median {m} vs constant {e}",
                    pl.name
                );
            }
        }
        // Consistency check from §3a: behind the isentropic fast rarefaction p = ρ^γ.
        let pl = BRIO_WU_PLATEAUS[1];
        assert!((pl.p - pl.rho.powf(BRIO_WU_GAMMA)).abs() < 2e-4);
    }

    #[test]
    fn analytic_reference_orszag_tang_loads() {
        let r = orszag_tang_reference().expect("Orszag-Tang cuts must be in <repo>/reference");
        // Row counts after merging the digitiser's duplicate abscissae (files have
        // 119 / 101 / 106 / 201 data rows).
        for (tab, q, n_file) in [
            (&r.rho, OrszagTangQuantity::Rho, 119),
            (&r.bx, OrszagTangQuantity::Bx, 101),
            (&r.by, OrszagTangQuantity::By, 106),
            (&r.log10_divb_err, OrszagTangQuantity::Log10DivBErr, 201),
        ] {
            assert_eq!(tab.columns, vec!["x".to_string(), q.column().to_string()]);
            assert!(
                tab.len() <= n_file && tab.len() + 5 >= n_file,
                "{q:?}: {} rows",
                tab.len()
            );
            let (a, b) = tab.x_range();
            assert!(
                (0.0..0.05).contains(&a) && b <= 1.0 && b > 0.95,
                "{q:?}: x range {a}..{b}"
            );
            assert!(tab.x().windows(2).all(|w| w[0] < w[1]));
        }
        // Spot values straight from the CSV (first data row of rho_vs_x.csv).
        assert!((r.rho.interp("rho", 0.00496894409937893) - 0.256744186046512).abs() < 1e-12);
        // Physically plausible ranges for OT at t = 0.5 (ρ0 = 25/(36π) = 0.221, B0 = 0.282).
        assert!(r
            .rho
            .col("rho")
            .unwrap()
            .iter()
            .all(|&v| v > 0.05 && v < 0.6));
        assert!(r.by.col("By").unwrap().iter().all(|&v| v.abs() < 0.6));
        assert!(r
            .log10_divb_err
            .col("log10_divB_err")
            .unwrap()
            .iter()
            .all(|&v| v < 0.0));
    }

    #[test]
    fn analytic_reference_table_merges_duplicates_and_sorts() {
        let t = Table::new(
            vec!["x".into(), "y".into()],
            vec![vec![2.0, 0.0, 1.0, 1.0], vec![20.0, 0.0, 10.0, 12.0]],
            "test",
        )
        .unwrap();
        assert_eq!(t.x(), &[0.0, 1.0, 2.0]);
        assert_eq!(t.col("y").unwrap(), &[0.0, 11.0, 20.0]);
        assert_eq!(t.interp("y", 0.5), 5.5);
        assert_eq!(t.interp("y", -3.0), 0.0);
        assert_eq!(t.interp("y", 9.0), 20.0);
        assert!(Table::new(vec!["x".into()], vec![vec![f64::NAN]], "t").is_err());
    }
}
