//! Placeholder until the command line lands (issue 3): there are no paper cases to regenerate yet.
fn main() {
    println!("nothing to regenerate yet: the paper cases arrive with the command line (issue 3)");
}
