//! Prints the expert table derived from the shipped taxonomy by the rules of PRIOR.md:
//! `cargo run -p inhand-policies --example derive_prior > policies/data/expert_prior.txt`.

fn main() {
    let taxonomy = inhand_policies::Taxonomy::shipped();
    let table = inhand_policies::derive_table(&taxonomy);
    print!("{}", table.to_text(inhand_policies::SHIPPED_PRIOR_HEADER));
}
