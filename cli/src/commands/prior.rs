//! `inhand prior`: the expert table in use, the table the rules derive, or why the
//! rules give a pair its class.

use crate::args::{PriorArgs, taxonomy};
use crate::backend::Backend;
use crate::output::Failure;
use indexmap::IndexMap;
use inhand_policies::{Category, ExpertTable, GraspId, SHIPPED_PRIOR_HEADER, derive_pair, derive_table};
use serde::Serialize;
use std::fmt;

/// A table: `{"grasps", "counts", "table"}` with `--json`, the table's text otherwise.
#[derive(Debug, Clone, PartialEq)]
pub struct Table(ExpertTable);

#[derive(Serialize)]
struct TableDocument {
    grasps: usize,
    counts: IndexMap<String, usize>,
    table: String,
}

impl Serialize for Table {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        TableDocument {
            grasps: self.0.len(),
            counts: self
                .0
                .counts()
                .iter()
                .map(|(c, n)| (c.symbol().to_string(), *n))
                .collect(),
            table: self.0.to_text(SHIPPED_PRIOR_HEADER),
        }
        .serialize(serializer)
    }
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0.to_text(SHIPPED_PRIOR_HEADER))
    }
}

/// How the rules classify a pair, and what the table in use says.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Explanation {
    a: GraspId,
    b: GraspId,
    category: String,
    actions: u32,
    reasons: Vec<String>,
    in_use: String,
}

impl fmt::Display for Explanation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = |g: GraspId| taxonomy().grasp(g).map(|g| g.name.as_str()).unwrap_or("");
        writeln!(f, "{} {} <-> {} {}", self.a, name(self.a), self.b, name(self.b))?;
        for r in &self.reasons {
            writeln!(f, "  {r}")?;
        }
        writeln!(
            f,
            "  rules give {}; the table in use has {}",
            self.category, self.in_use
        )
    }
}

/// `inhand prior`: the backend's table.
pub fn table(backend: &mut Backend) -> Result<Table, Failure> {
    Ok(Table(backend.model()?.table))
}

/// `inhand prior --derive`: the table the rules of PRIOR.md derive from the taxonomy.
pub fn derived() -> Table {
    Table(derive_table(taxonomy()))
}

/// `inhand prior --explain A-B`; `in_use` is the class the table in use gives it.
pub fn explain(
    args: &PriorArgs,
    in_use: impl FnOnce(GraspId, GraspId) -> Result<Category, Failure>,
) -> Result<Explanation, Failure> {
    let Some((a, b)) = args.explain else {
        return Err(Failure::input("--explain needs a pair A-B").about("explain"));
    };
    let (Some(ga), Some(gb)) = (taxonomy().grasp(a), taxonomy().grasp(b)) else {
        return Err(Failure::input("--explain: unknown grasp").about("explain"));
    };
    let d = derive_pair(ga, gb);
    Ok(Explanation {
        a,
        b,
        category: d.category.symbol().to_string(),
        actions: d.actions,
        reasons: d.reasons,
        in_use: in_use(a, b)?.symbol().to_string(),
    })
}
