fn main() {
    eprintln!("kinserve: server wiring in progress");
}
