//! How names a person types are matched to grasps and object classes: one rule, used
//! by the taxonomy and the object catalog here and by clients that resolve names
//! against a daemon's catalog, so a name means the same thing everywhere.

/// Lowercase, hyphen-separated form of a name: "Rubik's cube" -> "rubiks-cube".
///
/// ```
/// assert_eq!(inhand_policies::slugify("Rubik's cube"), "rubiks-cube");
/// assert_eq!(inhand_policies::slugify("Prismatic 2 Finger"), "prismatic-2-finger");
/// ```
pub fn slugify(name: &str) -> String {
    let mut slug = String::with_capacity(name.len());
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            slug.push(c.to_ascii_lowercase());
        } else if (c == ' ' || c == '-' || c == '_' || c == ',') && !slug.ends_with('-') {
            slug.push('-');
        }
    }
    slug.trim_matches('-').to_string()
}

/// What a grasp given as text is looked up by.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GraspKey {
    /// A number: the grasp's id (`"24"`, `" 9 "`).
    Id(u64),
    /// A name: compared with grasp slugs (`"Tip Pinch"` gives `"tip-pinch"`).
    Slug(String),
}

/// The key of a grasp given as text, or `None` when the text can name no grasp
/// (characters other than letters, digits, spaces, `-` and `_`).
///
/// ```
/// use inhand_policies::{GraspKey, grasp_key};
/// assert_eq!(grasp_key(" 9 "), Some(GraspKey::Id(9)));
/// assert_eq!(grasp_key("Tip Pinch"), Some(GraspKey::Slug("tip-pinch".into())));
/// assert_eq!(grasp_key("tip/pinch"), None);
/// ```
pub fn grasp_key(text: &str) -> Option<GraspKey> {
    let trimmed = text.trim();
    if let Ok(n) = trimmed.parse::<u64>() {
        return Some(GraspKey::Id(n));
    }
    trimmed
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, ' ' | '-' | '_'))
        .then(|| GraspKey::Slug(slugify(trimmed)))
}

/// The key an object given as text is looked up by (compared with class slugs and
/// the slugs of member names), or `None` when the text can name no object.
///
/// ```
/// assert_eq!(inhand_policies::object_key("Test Tube").as_deref(), Some("test-tube"));
/// assert_eq!(inhand_policies::object_key("rubik's cube").as_deref(), Some("rubiks-cube"));
/// assert_eq!(inhand_policies::object_key("pen;"), None);
/// ```
pub fn object_key(text: &str) -> Option<String> {
    text.chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, ' ' | '-' | '_' | '\''))
        .then(|| slugify(text))
}
