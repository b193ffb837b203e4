pub mod cli { pub fn run(_a: Vec<String>, _o: &mut dyn std::io::Write, _e: &mut dyn std::io::Write) -> i32 { 0 } }
