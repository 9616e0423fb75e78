fn main() {
    println!("wgc-sumo");
}
