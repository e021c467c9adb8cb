//! The object-independent expert prior: every transition between two grasp types
//! classified as simple (a), complex (h) or impossible (N), stored as the lower half
//! of a symmetric table (the seed's Appendix B form), and the rules that derived the
//! shipped table from the taxonomy's attributes.

use crate::taxonomy::{Grasp, GraspId, Opposition, Taxonomy, Thumb};
use std::fmt::Write as _;

/// Text of the shipped expert table (`policies/data/expert_prior.txt`).
pub const SHIPPED_PRIOR: &str = include_str!("../data/expert_prior.txt");

/// The expert's class for one transition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Category {
    /// `N`: needs an intermediate grasp or loses contact; p = 0.
    Impossible,
    /// `h`: two or more atomic in-hand actions; p = 0.2 by default.
    Complex,
    /// `a`: one atomic in-hand action; p = 0.8 by default.
    Simple,
}

impl Category {
    /// The table symbol: `N`, `h` or `a`.
    pub fn symbol(self) -> char {
        match self {
            Category::Impossible => 'N',
            Category::Complex => 'h',
            Category::Simple => 'a',
        }
    }

    fn from_symbol(token: &str) -> Option<Category> {
        match token {
            "N" => Some(Category::Impossible),
            "h" => Some(Category::Complex),
            "a" => Some(Category::Simple),
            _ => None,
        }
    }
}

/// Success probabilities given to the categories (section 4.3.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CategoryProbabilities {
    /// For `a` transitions (seed: 0.8).
    pub simple: f64,
    /// For `h` transitions (seed: 0.2).
    pub complex: f64,
}

impl Default for CategoryProbabilities {
    fn default() -> Self {
        CategoryProbabilities {
            simple: 0.8,
            complex: 0.2,
        }
    }
}

impl CategoryProbabilities {
    /// The probability of a category.
    pub fn of(self, category: Category) -> f64 {
        match category {
            Category::Impossible => 0.0,
            Category::Complex => self.complex,
            Category::Simple => self.simple,
        }
    }
}

/// Why an expert table was refused: where, and what was wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("prior table line {line}, column {column}: {message}")]
pub struct PriorParseError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub column: usize,
    /// What was expected and what was found.
    pub message: String,
}

/// A symmetric classification of every transition between `n` grasp types.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExpertTable {
    n: usize,
    cells: Vec<Category>,
}

impl ExpertTable {
    /// A table of `n` grasps where every transition is impossible.
    pub fn all_impossible(n: usize) -> ExpertTable {
        ExpertTable {
            n,
            cells: vec![Category::Impossible; n * n],
        }
    }

    /// The shipped table (derived by [`derive_table`] from the Feix taxonomy).
    pub fn shipped() -> ExpertTable {
        ExpertTable::parse(SHIPPED_PRIOR).expect("the shipped prior is valid")
    }

    /// Number of grasps.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True for a table of no grasps.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The class of the transition between grasps `a` and `b` (either order).
    /// A grasp to itself is `Simple` (staying cannot fail, eq. 4.9); ids outside the
    /// table are `Impossible`.
    pub fn get(&self, a: GraspId, b: GraspId) -> Category {
        self.get_at(a.index(), b.index())
    }

    /// [`ExpertTable::get`] by 0-based indices.
    fn get_at(&self, i: usize, j: usize) -> Category {
        if i >= self.n || j >= self.n {
            return Category::Impossible;
        }
        if i == j {
            return Category::Simple;
        }
        self.cells[i * self.n + j]
    }

    /// Sets the class of the transition between `a` and `b`, both ways.
    pub fn set(&mut self, a: GraspId, b: GraspId, category: Category) {
        self.set_at(a.index(), b.index(), category);
    }

    /// [`ExpertTable::set`] by 0-based indices.
    pub(crate) fn set_at(&mut self, i: usize, j: usize, category: Category) {
        if i >= self.n || j >= self.n || i == j {
            return;
        }
        self.cells[i * self.n + j] = category;
        self.cells[j * self.n + i] = category;
    }

    /// Parses the half-matrix text form: `#` comments and blank lines anywhere, a
    /// header `grasps N`, then rows `i | c1 c2 ... c(i-1)` for i = 2..=N in order,
    /// each symbol `N`, `a` or `h` classifying the transition between grasp i and
    /// grasp j. Errors give the line and column of the fault.
    ///
    /// ```
    /// use inhand_policies::{ExpertTable, Category, grasp_id};
    /// let t = ExpertTable::parse("grasps 3\n2 | a\n3 | N h\n").unwrap();
    /// assert_eq!(t.get(grasp_id!(3), grasp_id!(2)), Category::Complex);
    /// let err = ExpertTable::parse("grasps 3\n2 | a\n3 | N x\n").unwrap_err();
    /// assert_eq!((err.line, err.column), (3, 7));
    /// ```
    pub fn parse(text: &str) -> Result<ExpertTable, PriorParseError> {
        let mut table: Option<ExpertTable> = None;
        let mut next_row = 2usize;
        let mut last_line = 0;
        for (line_index, raw) in text.lines().enumerate() {
            let line = line_index + 1;
            last_line = line;
            let content = raw.split('#').next().unwrap_or("");
            let tokens = tokens_with_columns(content);
            if tokens.is_empty() {
                continue;
            }
            let fail = |column: usize, message: String| PriorParseError {
                line,
                column,
                message,
            };
            let Some(table) = table.as_mut() else {
                // The header.
                match tokens.as_slice() {
                    [(_, "grasps"), (column, count)] => {
                        let n = count
                            .parse::<usize>()
                            .ok()
                            .filter(|n| (2..=usize::from(GraspId::MAX)).contains(n))
                            .ok_or_else(|| {
                                fail(
                                    *column,
                                    format!("expected a grasp count 2-{}, found '{count}'", GraspId::MAX),
                                )
                            })?;
                        table = Some(ExpertTable::all_impossible(n));
                        continue;
                    }
                    [(column, word), ..] => {
                        return Err(fail(
                            *column,
                            format!("expected the header 'grasps N', found '{word}'"),
                        ));
                    }
                    [] => unreachable!("empty lines were skipped"),
                }
            };
            let (column, row_text) = tokens[0];
            if next_row > table.n {
                return Err(fail(
                    column,
                    format!("the table has {} rows; found more", table.n),
                ));
            }
            let row = row_text.parse::<usize>().map_err(|_| {
                fail(
                    column,
                    format!("expected row number {next_row}, found '{row_text}'"),
                )
            })?;
            if row != next_row {
                return Err(fail(column, format!("expected row {next_row}, found row {row}")));
            }
            match tokens.get(1) {
                Some((_, "|")) => {}
                Some((c, other)) => {
                    return Err(fail(
                        *c,
                        format!("expected '|' after the row number, found '{other}'"),
                    ));
                }
                None => {
                    return Err(fail(
                        column + row_text.len(),
                        "expected '|' after the row number".into(),
                    ));
                }
            }
            let symbols = &tokens[2..];
            for (j, (c, symbol)) in symbols.iter().enumerate() {
                if j + 1 >= row {
                    return Err(fail(*c, format!("row {row} has {} entries; found more", row - 1)));
                }
                let category = Category::from_symbol(symbol).ok_or_else(|| {
                    fail(
                        *c,
                        format!("expected N, a or h for grasps {row}-{}, found '{symbol}'", j + 1),
                    )
                })?;
                table.set_at(row - 1, j, category);
            }
            if symbols.len() < row - 1 {
                let end = raw.split('#').next().unwrap_or("").trim_end().chars().count() + 1;
                return Err(fail(
                    end,
                    format!("row {row} needs {} entries, found {}", row - 1, symbols.len()),
                ));
            }
            next_row += 1;
        }
        let table = table.ok_or(PriorParseError {
            line: last_line + 1,
            column: 1,
            message: "no header 'grasps N' found".into(),
        })?;
        if next_row <= table.n {
            return Err(PriorParseError {
                line: last_line + 1,
                column: 1,
                message: format!("the table ends before row {next_row} of {}", table.n),
            });
        }
        Ok(table)
    }

    /// Writes the table in the form [`ExpertTable::parse`] reads, with `header`
    /// lines as comments on top.
    pub fn to_text(&self, header: &str) -> String {
        let mut out = String::new();
        for line in header.lines() {
            let _ = writeln!(out, "# {line}").map(|_| ());
        }
        let _ = writeln!(out, "grasps {}", self.n);
        let width = self.n.to_string().len();
        let _ = write!(out, "{:>width$}   ", "#");
        for j in 1..self.n {
            let _ = write!(out, "{}", j % 10);
            if j + 1 < self.n {
                out.push(' ');
            }
        }
        out.push('\n');
        for i in 2..=self.n {
            let _ = write!(out, "{i:>width$} |");
            for j in 1..i {
                let _ = write!(out, " {}", self.get_at(i - 1, j - 1).symbol());
            }
            out.push('\n');
        }
        out
    }

    /// Counts of each category over unordered pairs.
    pub fn counts(&self) -> [(Category, usize); 3] {
        let mut counts = [
            (Category::Simple, 0),
            (Category::Complex, 0),
            (Category::Impossible, 0),
        ];
        for i in 0..self.n {
            for j in 0..i {
                let c = self.cells[i * self.n + j];
                if let Some(entry) = counts.iter_mut().find(|(k, _)| *k == c) {
                    entry.1 += 1;
                }
            }
        }
        counts
    }
}

fn tokens_with_columns(content: &str) -> Vec<(usize, &str)> {
    let mut tokens = Vec::new();
    let mut start: Option<(usize, usize)> = None; // (byte, column)
    let mut column = 0;
    for (byte, c) in content.char_indices() {
        column += 1;
        let split = c.is_whitespace() || c == '|';
        match (split, start) {
            (true, Some((b, col))) => {
                tokens.push((col, &content[b..byte]));
                start = None;
            }
            (false, None) => start = Some((byte, column)),
            _ => {}
        }
        if c == '|' {
            tokens.push((column, "|"));
        }
    }
    if let Some((b, col)) = start {
        tokens.push((col, &content[b..]));
    }
    tokens
}

/// Grasps the seed leaves out of every transition: 19 (distal type, for scissors) and
/// 21 (tripod variation, for chopsticks) address very specific objects (4.3.1).
pub const EXCLUDED_GRASPS: [u8; 2] = [19, 21];

/// Grasps that carry the object on hooked fingers without the thumb: 15 (fixed hook).
pub const HOOK_GRASPS: [u8; 1] = [15];

/// Per-pair corrections of the rules, each with the evidence for it. The rules need
/// none today; the mechanism stays so a robot team's correction is a documented line,
/// not a silent edit of the table.
pub const OVERRIDES: [(u8, u8, Category, &str); 0] = [];

/// Whether `g` can hand the object over to another opposition type (PRIOR.md, R2): a
/// pad grasp between the thumb and a single finger (the other three fingers and the
/// palm are free to take the object) or a pad grasp with the thumb adducted (the object
/// lies on extended fingers: flexing them carries it into the palm, and the thumb is
/// already where the side grasps put it).
///
/// ```
/// use inhand_policies::{Taxonomy, is_transfer_grasp, grasp_id};
/// let t = Taxonomy::shipped();
/// let transfer: Vec<u8> = t.grasps().iter().filter(|g| is_transfer_grasp(g)).map(|g| g.id.get()).collect();
/// assert_eq!(transfer, [9, 22, 24, 31, 33]);
/// ```
pub fn is_transfer_grasp(g: &Grasp) -> bool {
    g.opposition == Opposition::Pad && (g.vf2.digit_count() == 1 || g.thumb == Thumb::Adducted)
}

/// How the rules classified one pair of grasps, for `inhand prior --explain`.
#[derive(Clone, Debug, PartialEq)]
pub struct PairDerivation {
    /// The final class.
    pub category: Category,
    /// Atomic in-hand actions counted (0 when a rule made the pair impossible outright).
    pub actions: u32,
    /// One line per rule that applied.
    pub reasons: Vec<String>,
}

/// Applies the rules of `policies/data/PRIOR.md` to one pair of grasps.
///
/// ```
/// use inhand_policies::{Taxonomy, derive_pair, Category, grasp_id};
/// let t = Taxonomy::shipped();
/// let d = derive_pair(t.grasp(grasp_id!(9)).unwrap(), t.grasp(grasp_id!(8)).unwrap());
/// assert_eq!(d.category, Category::Simple);
/// // A palm grasp cannot reach a side grasp without a pad grasp in between.
/// let d = derive_pair(t.grasp(grasp_id!(2)).unwrap(), t.grasp(grasp_id!(16)).unwrap());
/// assert_eq!(d.category, Category::Impossible);
/// ```
pub fn derive_pair(a: &Grasp, b: &Grasp) -> PairDerivation {
    let mut reasons = Vec::new();
    let impossible = |reasons: Vec<String>| PairDerivation {
        category: Category::Impossible,
        actions: 0,
        reasons,
    };
    if let Some(g) = [a, b].into_iter().find(|g| EXCLUDED_GRASPS.contains(&g.id.get())) {
        reasons.push(format!(
            "R1: grasp {} ({}) takes part in no transition (seed 4.3.1)",
            g.id, g.name
        ));
        return impossible(reasons);
    }
    let mut actions = 0u32;
    let same_opposition = a.opposition == b.opposition;
    if !same_opposition {
        let pad = [a, b].into_iter().find(|g| g.opposition == Opposition::Pad);
        match pad {
            Some(pad) if is_transfer_grasp(pad) => {
                actions += 1;
                let how = if pad.vf2.digit_count() == 1 {
                    "the free fingers and palm take the object from the thumb-and-one-finger pinch"
                } else {
                    "the object on the extended fingers is carried over by flexing them"
                };
                reasons.push(format!(
                    "R2 opposition: +1, {} <-> {} through grasp {} ({how}); the thumb moves as part of it",
                    a.opposition, b.opposition, pad.id
                ));
            }
            Some(pad) => {
                reasons.push(format!(
                    "R2 opposition: {} <-> {} needs an intermediate grasp: grasp {} ({}) holds the object with several fingers and cannot hand it over (only a thumb-and-one-finger pad grasp or a pad grasp with the thumb adducted can) -> N",
                    a.opposition, b.opposition, pad.id, pad.name
                ));
                return impossible(reasons);
            }
            None => {
                reasons.push(format!(
                    "R2 opposition: {} <-> {} needs an intermediate pad grasp (the object passes through a pad contact) -> N",
                    a.opposition, b.opposition
                ));
                return impossible(reasons);
            }
        }
    } else {
        if a.thumb != b.thumb {
            actions += 1;
            reasons.push("R2 thumb: +1, abduct or adduct the thumb".into());
        }
        if a.kind != b.kind {
            actions += 1;
            reasons.push(format!(
                "R2 type: +1, {} <-> {}: the object moves between the fingertips and the finger surfaces or palm",
                a.kind, b.kind
            ));
        }
    }
    if a.vf2 != b.vf2 {
        let nested = a.vf2.is_subset_of(b.vf2) || b.vf2.is_subset_of(a.vf2);
        let n = if nested { 1 } else { 2 };
        actions += n;
        reasons.push(format!(
            "R2 fingers: +{n}, virtual finger 2 {} -> {}{}",
            a.vf2,
            b.vf2,
            if nested {
                ": place or lift fingers"
            } else {
                ": lift some fingers, place others (finger gaiting)"
            }
        ));
    }
    if a.vf3 != b.vf3 {
        actions += 1;
        reasons.push("R2 virtual finger 3: +1, place or lift the digit bracing the task force".into());
    }
    if actions == 0 {
        actions = 1;
        reasons.push("R2 same attributes: +1, one re-shaping of the hand to the object".into());
    }
    let mut category = match actions {
        0 | 1 => Category::Simple,
        2 => Category::Complex,
        _ => Category::Impossible,
    };
    reasons.push(format!(
        "R3: {actions} atomic action{} -> {}",
        if actions == 1 { "" } else { "s" },
        category.symbol()
    ));
    let hook = |g: &Grasp| HOOK_GRASPS.contains(&g.id.get());
    let entering_hook =
        (hook(a) && b.opposition != Opposition::Palm) || (hook(b) && a.opposition != Opposition::Palm);
    if entering_hook && category == Category::Simple {
        category = Category::Complex;
        reasons.push(
            "R4 hook: the object ends resting on hooked fingers without the thumb, unstable for a moment -> h"
                .into(),
        );
    }
    let (lo, hi) = if a.id < b.id {
        (a.id.get(), b.id.get())
    } else {
        (b.id.get(), a.id.get())
    };
    if let Some((_, _, c, why)) = OVERRIDES.iter().find(|(x, y, _, _)| (*x, *y) == (lo, hi)) {
        category = *c;
        reasons.push(format!("override -> {}: {why}", c.symbol()));
    }
    PairDerivation {
        category,
        actions,
        reasons,
    }
}

/// Derives the whole table from the taxonomy with the rules of `PRIOR.md`; the shipped
/// `expert_prior.txt` is exactly this table for the shipped taxonomy (a test checks it).
pub fn derive_table(taxonomy: &Taxonomy) -> ExpertTable {
    let mut table = ExpertTable::all_impossible(taxonomy.len());
    for a in taxonomy.grasps() {
        for b in taxonomy.grasps() {
            if a.id < b.id {
                table.set(a.id, b.id, derive_pair(a, b).category);
            }
        }
    }
    table
}

/// The comment block on top of the shipped table.
pub const SHIPPED_PRIOR_HEADER: &str =
    "inhand expert prior: the transition classes between the 33 Feix grasp types.
Lower half of a symmetric table: row i lists grasp i against grasps 1 .. i-1.
a = simple (one atomic in-hand action, p = 0.8), h = complex (two actions, p = 0.2),
N = impossible (needs an intermediate grasp or loses contact, p = 0).
Derived from the taxonomy attributes by the rules in PRIOR.md (inhand prior --derive).
Replace it with your own expert table in the same form: inhand --prior FILE ...";
