//! The `beltrami` command-line program.

fn main() {
    println!("beltrami");
}
