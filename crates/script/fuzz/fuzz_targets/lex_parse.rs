//! Lexer and parser on arbitrary bytes: must never panic or overflow the stack.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = inbetween_script::lexer::lex(&text, 0);
    let _ = inbetween_script::parser::parse(&text, 0);
});
