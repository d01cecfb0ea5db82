//! A hand-written recursive-descent parser (Pratt for expressions) with error recovery: after
//! a mistake it skips to the end of the statement and goes on, so one run reports every
//! independent mistake.

use scene::Span;
use scene::expr::BinOp;

use crate::ast::*;
use crate::lexer::{Tok, Token, lex};

/// A syntax error.
#[derive(Clone, Debug, PartialEq)]
pub struct ParseError {
    /// What is wrong.
    pub message: String,
    /// Where.
    pub span: Span,
    /// The label under the caret.
    pub label: String,
    /// A hint.
    pub help: Option<String>,
}

/// The deepest nesting of expressions and blocks accepted (deeper input is refused rather than
/// overflowing the stack).
pub const MAX_DEPTH: u32 = 200;

/// Parses a whole file; returns the items and every error found.
pub fn parse(src: &str, file: u32) -> (Vec<Item>, Vec<ParseError>) {
    let (toks, lex_errors) = lex(src, file);
    let mut p = Parser { src, toks, pos: 0, errors: Vec::new(), depth: 0, pending: Vec::new() };
    for e in lex_errors {
        p.errors.push(ParseError {
            message: e.message,
            span: e.span,
            label: "here".into(),
            help: None,
        });
    }
    let items = p.items(false);
    (items, p.errors)
}

/// Parses one expression (for tests and tools).
pub fn parse_expr(src: &str, file: u32) -> Result<Expr, Vec<ParseError>> {
    let (toks, lex_errors) = lex(src, file);
    if !lex_errors.is_empty() {
        return Err(lex_errors
            .into_iter()
            .map(|e| ParseError {
                message: e.message,
                span: e.span,
                label: "here".into(),
                help: None,
            })
            .collect());
    }
    let mut p = Parser { src, toks, pos: 0, errors: Vec::new(), depth: 0, pending: Vec::new() };
    let e = p.expr();
    p.skip_newlines();
    if p.peek() != Tok::Eof {
        let sp = p.span();
        p.err("unexpected text after the expression", sp, "expected the end here");
    }
    match e {
        Some(e) if p.errors.is_empty() => Ok(e),
        _ => Err(p.errors),
    }
}

struct Parser<'a> {
    src: &'a str,
    toks: Vec<Token>,
    pos: usize,
    errors: Vec<ParseError>,
    depth: u32,
    pending: Vec<ObjItem>,
}

type R<T> = Option<T>;

/// One part of a `handles` clause: the type names, then the left and right offsets.
type HandlePart = (Vec<Ident>, Option<Box<[HandleOffset; 2]>>);

const STMT_WORDS: [&str; 4] = ["at", "from", "over", "ease"];

/// The axis word meant by a channel name (`ty` → `y`) or an upper-case axis written where a
/// key's `handles` clause names a channel.
fn mistaken_axis(w: &str) -> Option<&'static str> {
    Some(match w {
        "X" | "tx" | "rx" | "sx" => "x",
        "Y" | "ty" | "ry" | "sy" => "y",
        "Z" | "tz" | "rz" | "sz" => "z",
        _ => return None,
    })
}

impl<'a> Parser<'a> {
    fn peek(&self) -> Tok {
        self.toks.get(self.pos).map_or(Tok::Eof, |t| t.tok)
    }
    fn peek_at(&self, k: usize) -> Tok {
        self.toks.get(self.pos + k).map_or(Tok::Eof, |t| t.tok)
    }
    fn span(&self) -> Span {
        self.toks.get(self.pos).or(self.toks.last()).map_or_else(Span::default, |t| t.span)
    }
    fn span_at(&self, k: usize) -> Span {
        self.toks.get(self.pos + k).or(self.toks.last()).map_or_else(Span::default, |t| t.span)
    }
    fn prev_span(&self) -> Span {
        if self.pos == 0 { self.span() } else { self.toks[self.pos - 1].span }
    }
    fn text_of(&self, s: Span) -> &'a str {
        self.src.get(s.start as usize..s.end as usize).unwrap_or("")
    }
    fn text(&self) -> &'a str {
        self.text_of(self.span())
    }
    fn text_at(&self, k: usize) -> &'a str {
        if self.peek_at(k) == Tok::Ident { self.text_of(self.span_at(k)) } else { "" }
    }
    fn bump(&mut self) -> Token {
        let t =
            self.toks.get(self.pos).copied().unwrap_or(Token { tok: Tok::Eof, span: self.span() });
        if self.pos < self.toks.len() - 1 {
            self.pos += 1;
        }
        t
    }
    fn is_word(&self, w: &str) -> bool {
        self.peek() == Tok::Ident && self.text() == w
    }
    fn eat_word(&mut self, w: &str) -> bool {
        if self.is_word(w) {
            self.bump();
            true
        } else {
            false
        }
    }
    fn eat(&mut self, t: Tok) -> bool {
        if self.peek() == t {
            self.bump();
            true
        } else {
            false
        }
    }
    fn err(&mut self, message: &str, span: Span, label: &str) {
        self.errors.push(ParseError {
            message: message.into(),
            span,
            label: label.into(),
            help: None,
        });
    }
    fn err_help(&mut self, message: &str, span: Span, label: &str, help: &str) {
        self.errors.push(ParseError {
            message: message.into(),
            span,
            label: label.into(),
            help: Some(help.into()),
        });
    }
    /// Where a missing token should have been: just after the previous token when the next
    /// one is on a later line (or the end), else at the next token.
    fn missing_at(&self) -> Span {
        let prev = self.prev_span();
        let next = self.span();
        let gap = self.src.get(prev.end as usize..next.start as usize).unwrap_or("");
        if self.peek() == Tok::Eof || gap.contains('\n') {
            Span::new(prev.file, prev.end, prev.end)
        } else {
            next
        }
    }

    fn describe(&self) -> String {
        match self.peek() {
            Tok::Eof => "the end of the file".into(),
            Tok::Newline => "the end of the line".into(),
            Tok::Raw => "a Rhai block".into(),
            _ => format!("`{}`", self.text()),
        }
    }
    fn expect(&mut self, t: Tok, what: &str) -> R<Token> {
        if self.peek() == t {
            Some(self.bump())
        } else {
            let msg = format!("expected {what}, found {}", self.describe());
            let sp = self.missing_at();
            self.err(&msg, sp, &format!("expected {what}"));
            None
        }
    }
    fn expect_word(&mut self, w: &str) -> R<()> {
        if self.eat_word(w) {
            Some(())
        } else {
            let msg = format!("expected `{w}`, found {}", self.describe());
            let sp = self.span();
            self.err(&msg, sp, &format!("expected `{w}`"));
            None
        }
    }
    fn ident(&mut self, what: &str) -> R<Ident> {
        if self.peek() == Tok::Ident {
            let t = self.bump();
            Some(Ident { name: self.text_of(t.span).into(), span: t.span })
        } else {
            let msg = format!("expected {what}, found {}", self.describe());
            let sp = self.span();
            self.err(&msg, sp, &format!("expected {what}"));
            None
        }
    }
    fn skip_newlines(&mut self) {
        while matches!(self.peek(), Tok::Newline | Tok::Semi) {
            self.bump();
        }
    }
    /// Skips to the end of the current statement (balanced braces), after an error.
    fn recover(&mut self) {
        let mut depth = 0i32;
        loop {
            match self.peek() {
                Tok::Eof => return,
                Tok::LBrace => depth += 1,
                Tok::RBrace => {
                    if depth == 0 {
                        return;
                    }
                    depth -= 1;
                    if depth == 0 {
                        self.bump();
                        return;
                    }
                }
                Tok::Newline | Tok::Semi if depth == 0 => return,
                _ => {}
            }
            self.bump();
        }
    }
    fn end_of_stmt(&mut self) -> bool {
        // A statement that ends with a block may be followed directly by the next one.
        if self.pos > 0 && self.toks[self.pos - 1].tok == Tok::RBrace {
            return true;
        }
        match self.peek() {
            Tok::Newline | Tok::Semi => {
                self.bump();
                true
            }
            Tok::Eof | Tok::RBrace => true,
            _ => {
                let msg = format!("expected the end of the statement, found {}", self.describe());
                let sp = self.span();
                self.err(&msg, sp, "expected a new line or `;` here");
                false
            }
        }
    }
    fn enter(&mut self) -> R<()> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            let sp = self.span();
            if self.errors.last().is_none_or(|e| e.message != "nesting too deep") {
                self.err(
                    "nesting too deep",
                    sp,
                    &format!("more than {MAX_DEPTH} levels of brackets or blocks"),
                );
            }
            return None;
        }
        Some(())
    }

    // ------------------------------------------------------------------ items

    fn items(&mut self, in_block: bool) -> Vec<Item> {
        let mut items = Vec::new();
        loop {
            self.skip_newlines();
            match self.peek() {
                Tok::Eof => break,
                Tok::RBrace if in_block => break,
                Tok::RBrace => {
                    let sp = self.span();
                    self.err("unmatched `}`", sp, "nothing to close here");
                    self.bump();
                    continue;
                }
                _ => {}
            }
            let before = self.errors.len();
            let start = self.pos;
            match self.item() {
                Some(it) => {
                    items.push(it);
                    if !self.end_of_stmt() {
                        self.recover();
                    }
                }
                None => {
                    if self.errors.len() == before {
                        let sp = self.span();
                        self.err("cannot parse this statement", sp, "here");
                    }
                    self.recover();
                }
            }
            if self.pos == start {
                self.bump();
            }
        }
        items
    }

    fn item(&mut self) -> R<Item> {
        let start = self.span();
        if self.peek() != Tok::Ident {
            let msg = format!("expected a statement, found {}", self.describe());
            self.err_help(&msg, start, "a statement starts with a word", "statements start with `object`, `set`, `change`, `key`, `expression`, `actor`, … or `object.channel = …`");
            return None;
        }
        // `a.b = …` is a binding whatever `a` is called.
        if self.peek_at(1) == Tok::Dot
            && self.peek_at(2) == Tok::Ident
            && self.peek_at(3) == Tok::Assign
        {
            let c = self.chanref()?;
            self.bump();
            let e = self.expr()?;
            let sp = start.to(self.prev_span());
            return Some(Item::Binding(c, e, sp));
        }
        let word = self.text();
        match word {
            "fps" | "frames" | "start" | "end" | "seed" | "image" | "background" | "use" => {
                self.setting()
            }
            "object" | "camera" | "actor" => self.object(),
            "let" => {
                self.bump();
                let name = self.ident("a name")?;
                self.expect(Tok::Assign, "`=`")?;
                let e = self.expr()?;
                Some(Item::Let(name, e, start.to(self.prev_span())))
            }
            "set" => self.set(),
            "change" => self.change(),
            "key" => self.key(),
            "repeat" => self.repeat(),
            "expr" | "expression" => self.block_item(),
            "setup" => {
                self.bump();
                self.expect_word("rhai")?;
                self.expect(Tok::LBrace, "`{`")?;
                let raw = self.expect(Tok::Raw, "Rhai code")?;
                self.expect(Tok::RBrace, "`}`")?;
                Some(Item::Setup(raw.span, start.to(self.prev_span())))
            }
            "avar" => {
                self.bump();
                let c = self.chanref()?;
                let it = self.avar_rest(c.attr.clone(), start)?;
                Some(Item::Avar(c, it))
            }
            "node" => {
                self.bump();
                let name = self.ident("a node name")?;
                self.expect(Tok::Assign, "`=`")?;
                let ty = self.ident("a node type")?;
                self.expect(Tok::LParen, "`(`")?;
                let mut args = Vec::new();
                while self.peek() != Tok::RParen {
                    if self.peek() == Tok::Ident && self.peek_at(1) == Tok::Colon {
                        let n = self.ident("a name")?;
                        self.bump();
                        let v = self.expr()?;
                        let sp = n.span.to(v.span);
                        args.push(Expr { kind: ExprKind::Named(n, Box::new(v)), span: sp });
                    } else {
                        args.push(self.expr()?);
                    }
                    if !self.eat(Tok::Comma) {
                        break;
                    }
                }
                self.expect(Tok::RParen, "`)` to close the arguments")?;
                Some(Item::Node(name, ty, args, start.to(self.prev_span())))
            }
            "output" => {
                self.bump();
                let n = self.ident("a node name")?;
                let label = if self.eat_word("as") { Some(self.primary()?) } else { None };
                Some(Item::Output(n, label, start.to(self.prev_span())))
            }
            _ => {
                if self.peek_at(1) == Tok::Dot {
                    let msg = "expected `=` after the channel";
                    let c = self.chanref()?;
                    let sp = self.span();
                    self.err_help(
                        msg,
                        sp,
                        "expected `=`",
                        &format!(
                            "to drive {}.{} by an expression write `{}.{} = …`",
                            c.object.name, c.attr.name, c.object.name, c.attr.name
                        ),
                    );
                    return None;
                }
                let msg = format!("unknown statement `{word}`");
                self.err_help(&msg, start, "not a statement", &suggest_statement(word));
                None
            }
        }
    }

    fn setting(&mut self) -> R<Item> {
        let start = self.span();
        let name = self.ident("a setting")?;
        let mut args = Vec::new();
        match name.name.as_str() {
            "frames" => {
                args.push(self.term()?);
                if !self.eat(Tok::DotDot) {
                    self.expect_word("to")?;
                }
                args.push(self.term()?);
            }
            "use" => {
                self.expect_word("camera")?;
                let c = self.ident("a camera name")?;
                args.push(Expr { kind: ExprKind::Name(c.name), span: c.span });
            }
            _ => {
                while !matches!(self.peek(), Tok::Newline | Tok::Semi | Tok::Eof | Tok::RBrace) {
                    args.push(self.term()?);
                }
            }
        }
        Some(Item::Setting(name, args, start.to(self.prev_span())))
    }

    fn object(&mut self) -> R<Item> {
        let start = self.span();
        let kw = self.ident("object")?;
        let kind = match kw.name.as_str() {
            "camera" => ObjKind::Camera,
            "actor" => ObjKind::Actor,
            _ => ObjKind::Object,
        };
        let name = self.ident("an object name")?;
        let parent =
            if self.eat_word("parent") { Some(self.ident("the parent's name")?) } else { None };
        let mut body = Vec::new();
        if self.eat_word("active") {
            let (a, b) = self.active_range()?;
            body.push(ObjItem::Active(a, b));
        }
        if self.peek() == Tok::LBrace {
            self.bump();
            self.enter()?;
            loop {
                self.skip_newlines();
                if matches!(self.peek(), Tok::RBrace | Tok::Eof) {
                    break;
                }
                let before = self.pos;
                match self.obj_item() {
                    Some(it) => {
                        body.push(it);
                        body.append(&mut self.pending);
                        if !self.end_of_stmt() {
                            self.recover();
                        }
                    }
                    None => self.recover(),
                }
                if self.pos == before {
                    self.bump();
                }
            }
            self.depth -= 1;
            self.expect(Tok::RBrace, "`}` to close the object")?;
        }
        Some(Item::Object { kind, name, parent, body, span: start.to(self.prev_span()) })
    }

    fn active_range(&mut self) -> R<(Expr, Expr)> {
        self.eat_word("from");
        self.eat_word("frame");
        let a = self.term()?;
        if !self.eat(Tok::DotDot) {
            self.expect_word("to")?;
        }
        self.eat_word("frame");
        let b = self.term()?;
        Some((a, b))
    }

    fn avar_rest(&mut self, name: Ident, start: Span) -> R<ObjItem> {
        let value = if self.eat(Tok::Assign) { Some(self.expr()?) } else { None };
        let data = if self.eat_word("from") {
            let file = self.primary()?;
            self.expect_word("column")?;
            let col = self.term()?;
            let tcol = if self.eat_word("time") {
                self.expect_word("column")?;
                Some(self.term()?)
            } else {
                None
            };
            Some((file, col, tcol))
        } else {
            None
        };
        Some(ObjItem::Avar { name, value, data, span: start.to(self.prev_span()) })
    }

    fn obj_item(&mut self) -> R<ObjItem> {
        let start = self.span();
        if self.peek() == Tok::Ident
            && self.peek_at(1) == Tok::Assign
            && !matches!(self.text(), "let" | "state")
        {
            // `attr = value`: a rest value in objects (an assignment in actors is a statement).
            let name = self.ident("a channel")?;
            self.bump();
            let e = self.expr()?;
            return Some(ObjItem::Rest(name, e, start.to(self.prev_span())));
        }
        let w = self.text();
        match w {
            "avar" => {
                self.bump();
                let name = self.ident("an avar name")?;
                self.avar_rest(name, start)
            }
            "rotate" => {
                self.bump();
                self.expect_word("order")?;
                Some(ObjItem::RotateOrder(self.ident("an order such as xyz")?))
            }
            "geometry" => {
                self.bump();
                Some(ObjItem::Geometry(self.ident("a node name")?))
            }
            "fov" | "near" | "far" => {
                let n = self.ident("a parameter")?;
                self.eat(Tok::Assign);
                Some(ObjItem::CameraParam(n, self.expr()?))
            }
            "position" | "rotation" | "scale" if self.peek_at(1) != Tok::Dot => {
                let n = self.ident("a transform")?;
                self.eat(Tok::Assign);
                let vals = self.value_list()?;
                let sp = start.to(self.prev_span());
                let comps = ["x", "y", "z"];
                let prefix = &n.name[..1];
                let mut items = Vec::new();
                if vals.len() == 1 && n.name == "scale" {
                    for c in comps {
                        items.push(ObjItem::Rest(
                            Ident { name: format!("s{c}").into(), span: n.span },
                            vals[0].clone(),
                            sp,
                        ));
                    }
                } else if vals.len() == 3 {
                    let p = if prefix == "p" { "t" } else { prefix };
                    for (c, v) in comps.iter().zip(vals) {
                        items.push(ObjItem::Rest(
                            Ident { name: format!("{p}{c}").into(), span: n.span },
                            v,
                            sp,
                        ));
                    }
                } else {
                    self.err(&format!("`{}` needs three values", n.name), sp, "here");
                    return None;
                }
                // Three rest values as one item list: return the first, queue the rest.
                let mut it = items.into_iter();
                let first = it.next()?;
                let rest: Vec<ObjItem> = it.collect();
                self.pending.extend(rest);
                Some(first)
            }
            "look" => {
                self.bump();
                self.expect_word("at")?;
                let vals = self.value_list()?;
                Some(ObjItem::LookAt(vals, start.to(self.prev_span())))
            }
            "active" => {
                self.bump();
                let (a, b) = self.active_range()?;
                Some(ObjItem::Active(a, b))
            }
            "on" => {
                self.bump();
                let msg = self.ident("a message name")?;
                let mut params = Vec::new();
                if self.eat(Tok::LParen) {
                    while self.peek() == Tok::Ident {
                        params.push(self.ident("a parameter")?);
                        if !self.eat(Tok::Comma) {
                            break;
                        }
                    }
                    self.expect(Tok::RParen, "`)`")?;
                }
                let body = self.block()?;
                Some(ObjItem::On(msg, params, body, start.to(self.prev_span())))
            }
            "every" => {
                self.bump();
                self.expect_word("frame")?;
                let body = self.block()?;
                Some(ObjItem::Every(body, start.to(self.prev_span())))
            }
            _ => Some(ObjItem::Stmt(self.stmt()?)),
        }
    }

    /// `a.b`
    fn chanref(&mut self) -> R<ChanRef> {
        let object = self.ident("an object name")?;
        self.expect(Tok::Dot, "`.`")?;
        let attr = self.ident("a channel name")?;
        Some(ChanRef { object, attr })
    }

    /// A target after `set`/`change`/`key`: the ANIMA form `position NAME` / `rotation NAME
    /// AXES`, or `NAME.position`, `NAME.rotation [x]`, `NAME.channel`.
    fn target(&mut self) -> R<Target> {
        let start = self.span();
        let w = self.text();
        if matches!(w, "position" | "rotation" | "scale" | "translation" | "orientation")
            && self.peek_at(1) == Tok::Ident
        {
            self.bump();
            let object = self.ident("an object name")?;
            let what = match w {
                "position" | "translation" => What::Position,
                "scale" => What::Scale,
                _ => What::Rotation(self.axes()?),
            };
            return Some(Target { object, what, span: start.to(self.prev_span()) });
        }
        let object = self.ident("an object name")?;
        if !self.eat(Tok::Dot) {
            let msg = format!("expected `.` and a channel after `{}`", object.name);
            let sp = self.span();
            self.err_help(
                &msg,
                sp,
                "expected `.`",
                "write `set position NAME x y z at frame N` or `set NAME.tx to v at frame N`",
            );
            return None;
        }
        let attr = self.ident("a channel name")?;
        let what = match attr.name.as_str() {
            "position" | "translation" => What::Position,
            "scale" => What::Scale,
            "rotation" | "orientation" => What::Rotation(self.axes()?),
            _ => What::Channel(attr),
        };
        Some(Target { object, what, span: start.to(self.prev_span()) })
    }

    /// Optional axes: `X`, `y`, `[X,Y,Z]`, `[X]` (empty: all three).
    fn axes(&mut self) -> R<Vec<usize>> {
        let axis = |s: &str| match s {
            "X" | "x" => Some(0),
            "Y" | "y" => Some(1),
            "Z" | "z" => Some(2),
            _ => None,
        };
        if self.peek() == Tok::LBracket {
            self.bump();
            let mut v = Vec::new();
            loop {
                let id = self.ident("an axis X, Y or Z")?;
                match axis(&id.name) {
                    Some(a) => {
                        if !v.contains(&a) {
                            v.push(a)
                        }
                    }
                    None => {
                        self.err(
                            &format!("`{}` is not an axis", id.name),
                            id.span,
                            "expected X, Y or Z",
                        );
                        return None;
                    }
                }
                if !self.eat(Tok::Comma) {
                    break;
                }
            }
            self.expect(Tok::RBracket, "`]`")?;
            return Some(v);
        }
        if self.peek() == Tok::Ident
            && let Some(a) = axis(self.text())
        {
            self.bump();
            return Some(vec![a]);
        }
        Some(Vec::new())
    }

    /// Values of a statement: `(x, y, z)` or space-separated terms up to a keyword.
    fn value_list(&mut self) -> R<Vec<Expr>> {
        let mut v = Vec::new();
        loop {
            if matches!(self.peek(), Tok::Newline | Tok::Semi | Tok::Eof | Tok::RBrace | Tok::Comma)
            {
                break;
            }
            if self.peek() == Tok::Ident && STMT_WORDS.contains(&self.text()) {
                break;
            }
            let t = self.term()?;
            if let ExprKind::Vector(items) = t.kind {
                v.extend(items);
            } else {
                v.push(t);
            }
        }
        if v.is_empty() {
            let msg = format!("expected a value, found {}", self.describe());
            let sp = self.span();
            self.err(&msg, sp, "expected a value");
            return None;
        }
        Some(v)
    }

    fn values_for(&mut self, target: &Target) -> R<Vec<Expr>> {
        match &target.what {
            What::Channel(_) => Some(vec![self.expr()?]),
            What::Rotation(axes) if !axes.is_empty() => Some(vec![self.expr()?]),
            _ => self.value_list(),
        }
    }

    /// `at [frame] n`
    fn at_frame(&mut self) -> R<Expr> {
        self.expect_word("at")?;
        self.frame_number()
    }

    fn frame_number(&mut self) -> R<Expr> {
        if self.is_word("frame")
            && matches!(self.peek_at(1), Tok::Num(_) | Tok::Ident | Tok::LParen | Tok::Minus)
        {
            self.bump();
        }
        self.term()
    }

    fn set(&mut self) -> R<Item> {
        let start = self.span();
        self.bump();
        let target = self.target()?;
        let relative = if self.eat_word("by") {
            true
        } else {
            // ANIMA II's `set position NAME x y z` has no `to`.
            self.eat_word("to");
            false
        };
        let values = self.values_for(&target)?;
        let at = self.at_frame()?;
        Some(Item::Set { target, relative, values, at, span: start.to(self.prev_span()) })
    }

    fn change(&mut self) -> R<Item> {
        let start = self.span();
        self.bump();
        let target = self.target()?;
        let relative = if self.eat_word("by") {
            true
        } else if self.eat_word("to") {
            false
        } else {
            let msg =
                format!("expected `to` (absolute) or `by` (relative), found {}", self.describe());
            let sp = self.span();
            self.err(&msg, sp, "expected `to` or `by`");
            return None;
        };
        let values = self.values_for(&target)?;
        let frames = self.frame_span()?;
        let ease = self.ease()?;
        Some(Item::Change {
            target,
            relative,
            values,
            frames,
            ease,
            span: start.to(self.prev_span()),
        })
    }

    fn frame_span(&mut self) -> R<FrameSpan> {
        if self.eat_word("over") {
            return Some(FrameSpan::Over(self.term()?));
        }
        if !self.eat_word("from") {
            let msg = format!(
                "expected `from frame A to frame B` or `over N`, found {}",
                self.describe()
            );
            let sp = self.span();
            self.err(&msg, sp, "expected `from`");
            return None;
        }
        let a = self.frame_number()?;
        if !self.eat(Tok::DotDot) {
            self.expect_word("to")?;
        }
        let b = self.frame_number()?;
        Some(FrameSpan::Range(a, b))
    }

    /// An optional argument list `( EXPR, … )` (a trailing comma allowed): the arguments and
    /// the span from `(` to `)`, or `None` when the next token is not `(`.
    fn opt_args(&mut self) -> R<Option<(Vec<Expr>, Span)>> {
        if self.peek() != Tok::LParen {
            return Some(None);
        }
        let open = self.span();
        self.bump();
        let mut args = Vec::new();
        while self.peek() != Tok::RParen {
            args.push(self.expr()?);
            if !self.eat(Tok::Comma) {
                break;
            }
        }
        self.expect(Tok::RParen, "`)`")?;
        Some(Some((args, open.to(self.prev_span()))))
    }

    fn ease(&mut self) -> R<Option<EaseSpec>> {
        if !self.eat_word("ease") {
            return Some(None);
        }
        let name = self.ident("an easing name")?;
        let args = self.opt_args()?.map_or_else(Vec::new, |(args, _)| args);
        let mode = if matches!(self.text_at(0), "in" | "out" | "inout") {
            Some(self.ident("a mode")?)
        } else {
            None
        };
        Some(Some(EaseSpec { name, args, mode }))
    }

    fn key(&mut self) -> R<Item> {
        let start = self.span();
        self.bump();
        let target = self.target()?;
        let mut keys = Vec::new();
        let mut handles = Vec::new();
        let mut eases = Vec::new();
        loop {
            let v = self.values_for(&target)?;
            let f = self.at_frame()?;
            keys.push((v, f));
            let (mut h, mut e) = (None, None);
            // `handles …` and `ease …`, each at most once, in either order.
            loop {
                if h.is_none() && self.is_word("handles") {
                    h = Some(self.key_handles()?);
                } else if e.is_none() && self.is_word("ease") {
                    e = Some(self.key_ease()?);
                } else {
                    break;
                }
            }
            handles.push(h);
            eases.push(e);
            if !self.eat(Tok::Comma) {
                break;
            }
        }
        let (mut interp, mut extrapolate) = (None, None);
        loop {
            if interp.is_none() && self.eat_word("interp") {
                interp = Some(self.ident("an interpolation name")?);
            } else if extrapolate.is_none() && self.is_word("extrapolate") {
                extrapolate = Some(self.key_extrapolate()?);
            } else {
                break;
            }
        }
        Some(Item::Key {
            target,
            keys,
            handles,
            eases,
            interp,
            extrapolate,
            span: start.to(self.prev_span()),
        })
    }

    /// `ease FAMILY [in|out|inout|in_out]` after a key.
    fn key_ease(&mut self) -> R<KeyEase> {
        let start = self.span();
        self.bump();
        let family = self.ident("a Penner family (sine, quad, cubic, …)")?;
        let (args, args_span) = match self.opt_args()? {
            Some((args, span)) => (args, Some(span)),
            None => (Vec::new(), None),
        };
        let mode = if matches!(self.text_at(0), "in" | "out" | "inout" | "in_out") {
            Some(self.ident("a mode")?)
        } else {
            None
        };
        Some(KeyEase { family, args, args_span, mode, span: start.to(self.prev_span()) })
    }

    /// `extrapolate MODE` or `extrapolate [pre MODE] [post MODE]` after a key list.
    fn key_extrapolate(&mut self) -> R<KeyExtrapolate> {
        let start = self.span();
        self.bump();
        let (mut both, mut pre, mut post) = (None, None, None);
        let (mut both_arg, mut pre_arg, mut post_arg) = (None, None, None);
        if self.eat_word("pre") {
            pre = Some(self.ident("an extrapolation mode")?);
            pre_arg = self.extrapolation_arg()?;
            if self.eat_word("post") {
                post = Some(self.ident("an extrapolation mode")?);
                post_arg = self.extrapolation_arg()?;
            }
        } else if self.eat_word("post") {
            post = Some(self.ident("an extrapolation mode")?);
            post_arg = self.extrapolation_arg()?;
        } else if self.peek() == Tok::Ident {
            both = Some(self.ident("an extrapolation mode")?);
            both_arg = self.extrapolation_arg()?;
        } else {
            let msg = format!(
                "expected an extrapolation mode, `pre` or `post`, found {}",
                self.describe()
            );
            let sp = self.span();
            self.err_help(
                &msg,
                sp,
                "expected a mode",
                "write `extrapolate cycle` or `extrapolate pre constant post linear`",
            );
            return None;
        }
        Some(KeyExtrapolate {
            both,
            pre,
            post,
            both_arg,
            pre_arg,
            post_arg,
            span: start.to(self.prev_span()),
        })
    }

    /// The number after an extrapolation mode (`cycle 3`, `sloped -0.5`), when written.
    fn extrapolation_arg(&mut self) -> R<Option<Expr>> {
        let written = match self.peek() {
            Tok::Num(_) | Tok::Minus | Tok::LParen => true,
            Tok::Ident => !matches!(self.text(), "pre" | "post" | "interp" | "extrapolate"),
            _ => false,
        };
        if written { Some(Some(self.term()?)) } else { Some(None) }
    }

    /// `handles [PART] { AXIS PART }`, where a part is `TYPE [TYPE] [(dt, dv) (dt, dv)]` or
    /// `(dt, dv) (dt, dv)`: one part for every channel, then parts of single channels.
    fn key_handles(&mut self) -> R<KeyHandles> {
        let start = self.span();
        self.bump();
        let (types, offsets) = self.handle_part()?;
        let mut channels: Vec<ChannelHandles> = Vec::new();
        while self.peek() == Tok::Ident {
            let w = self.text();
            if matches!(w, "x" | "y" | "z") {
                let axis = self.ident("an axis")?;
                let (types, offsets) = self.handle_part()?;
                if types.is_empty() && offsets.is_none() {
                    let msg = format!(
                        "expected the handles of channel `{}`: a handle type or handle offsets, found {}",
                        axis.name,
                        self.describe()
                    );
                    let sp = self.span();
                    let help = format!(
                        "write `handles {0} auto` or `handles {0} aligned (-2, 0) (2, 0)`",
                        axis.name
                    );
                    self.err_help(&msg, sp, "expected a handle type or `(`", &help);
                    return None;
                }
                let span = axis.span.to(self.prev_span());
                channels.push(ChannelHandles { axis, types, offsets, span });
            } else if let Some(axis) = mistaken_axis(w) {
                let msg = format!(
                    "a channel of a key's `handles` is named by its axis, not `{w}`: did you mean `{axis}`?"
                );
                let sp = self.span();
                let help = format!("write e.g. `handles {axis} aligned (-2, 1) (2, -1)`");
                self.err_help(&msg, sp, "not an axis", &help);
                return None;
            } else {
                break;
            }
        }
        if types.is_empty() && offsets.is_none() && channels.is_empty() {
            let msg =
                format!("expected a handle type or handle offsets, found {}", self.describe());
            let sp = self.span();
            self.err_help(
                &msg,
                sp,
                "expected a handle type or `(`",
                "write `handles auto`, `handles vector free (0, 0) (2, 1)`, `handles (-2, 0) (2, 0)` or, per channel, `handles x auto y (-2, 0) (2, 0)`",
            );
            return None;
        }
        Some(KeyHandles { types, offsets, channels, span: start.to(self.prev_span()) })
    }

    /// One part of a `handles` clause: up to two type names, then optionally the left and
    /// right offsets (both empty when neither is written).
    fn handle_part(&mut self) -> R<HandlePart> {
        let mut types = Vec::new();
        while types.len() < 2
            && self.peek() == Tok::Ident
            && !matches!(self.text(), "interp" | "ease" | "extrapolate" | "x" | "y" | "z")
            && mistaken_axis(self.text()).is_none()
        {
            types.push(self.ident("a handle type")?);
        }
        let offsets = if self.peek() == Tok::LParen {
            let l = self.handle_offset()?;
            if self.peek() != Tok::LParen {
                let msg = format!(
                    "expected the right handle `(dframes, dvalue)` after the left one, found {}",
                    self.describe()
                );
                let sp = self.span();
                self.err_help(
                    &msg,
                    sp,
                    "expected `(`",
                    "give both handles: `handles (-2, 0) (2, 0)` (left, then right)",
                );
                return None;
            }
            let r = self.handle_offset()?;
            Some(Box::new([l, r]))
        } else {
            None
        };
        Some((types, offsets))
    }

    /// `(dt, dv)`: exactly two numbers in parentheses.
    fn handle_offset(&mut self) -> R<HandleOffset> {
        let t = self.term()?;
        let span = t.span;
        match t.kind {
            ExprKind::Vector(items) if items.len() == 2 => {
                let mut it = items.into_iter();
                let (dt, dv) = (it.next()?, it.next()?);
                Some(HandleOffset { dt, dv, span })
            }
            ExprKind::Vector(items) => {
                let msg = format!(
                    "a handle offset is `(dframes, dvalue)`: 2 numbers, but {} were given",
                    items.len()
                );
                self.err_help(&msg, span, "wrong number of numbers", "write e.g. `(-2, 0.5)`");
                None
            }
            _ => {
                self.err_help(
                    "a handle offset is `(dframes, dvalue)`: 2 numbers, but 1 was given",
                    span,
                    "wrong number of numbers",
                    "write e.g. `(-2, 0.5)`",
                );
                None
            }
        }
    }

    fn repeat(&mut self) -> R<Item> {
        let start = self.span();
        self.bump();
        let count = self.term()?;
        self.eat_word("times");
        self.expect_word("every")?;
        let every = self.term()?;
        self.eat_word("frames");
        let from = if self.eat_word("from") {
            self.eat_word("frame");
            Some(self.term()?)
        } else {
            None
        };
        self.expect(Tok::LBrace, "`{`")?;
        self.enter()?;
        let body = self.items(true);
        self.depth -= 1;
        self.expect(Tok::RBrace, "`}` to close the repeat")?;
        Some(Item::Repeat { count, every, from, body, span: start.to(self.prev_span()) })
    }

    fn block_item(&mut self) -> R<Item> {
        let start = self.span();
        self.bump();
        let name = if self.peek() == Tok::Ident && self.text() != "rhai" {
            Some(self.ident("a name")?)
        } else {
            None
        };
        if self.eat_word("rhai") {
            let mut inputs = Vec::new();
            let mut outputs = Vec::new();
            if self.eat(Tok::LParen) {
                loop {
                    let w = self.ident("`in` or `out`")?;
                    self.expect(Tok::Colon, "`:`")?;
                    let list = match w.name.as_str() {
                        "in" => &mut inputs,
                        "out" => &mut outputs,
                        _ => {
                            self.err("expected `in:` or `out:`", w.span, "here");
                            return None;
                        }
                    };
                    while self.peek() == Tok::Ident {
                        let c = self.chanref()?;
                        list.push(c);
                        if !self.eat(Tok::Comma) {
                            break;
                        }
                    }
                    if !self.eat(Tok::Semi) {
                        break;
                    }
                }
                self.expect(Tok::RParen, "`)`")?;
            }
            self.expect(Tok::LBrace, "`{`")?;
            let raw = self.expect(Tok::Raw, "Rhai code")?;
            self.expect(Tok::RBrace, "`}`")?;
            return Some(Item::Rhai {
                name,
                inputs,
                outputs,
                code: raw.span,
                span: start.to(self.prev_span()),
            });
        }
        let body = self.block()?;
        Some(Item::Block(name, body, start.to(self.prev_span())))
    }

    // ------------------------------------------------------------------ statements

    fn block(&mut self) -> R<Vec<Stmt>> {
        self.skip_newlines_only();
        self.expect(Tok::LBrace, "`{`")?;
        self.enter()?;
        let mut stmts = Vec::new();
        loop {
            self.skip_newlines();
            if matches!(self.peek(), Tok::RBrace | Tok::Eof) {
                break;
            }
            let before = self.pos;
            match self.stmt() {
                Some(s) => {
                    stmts.push(s);
                    if !self.end_of_stmt() {
                        self.recover();
                    }
                }
                None => self.recover(),
            }
            if self.pos == before {
                self.bump();
            }
        }
        self.depth -= 1;
        self.expect(Tok::RBrace, "`}` to close the block")?;
        Some(stmts)
    }

    fn skip_newlines_only(&mut self) {
        while self.peek() == Tok::Newline {
            self.bump();
        }
    }

    fn stmt(&mut self) -> R<Stmt> {
        let start = self.span();
        if self.peek() != Tok::Ident {
            let msg = format!("expected a statement, found {}", self.describe());
            self.err(&msg, start, "expected an assignment, `let`, `if`, `send`, …");
            return None;
        }
        match self.text() {
            "let" | "state" => {
                let kw = self.bump();
                let name = self.ident("a name")?;
                self.expect(Tok::Assign, "`=`")?;
                let e = self.expr()?;
                Some(if self.text_of(kw.span) == "let" {
                    Stmt::Let(name, e)
                } else {
                    Stmt::State(name, e)
                })
            }
            "init" if self.peek_at(1) == Tok::LBrace || self.peek_at(1) == Tok::Newline => {
                self.bump();
                let b = self.block()?;
                Some(Stmt::Init(b, start.to(self.prev_span())))
            }
            "if" => {
                self.bump();
                self.enter()?;
                let c = self.expr()?;
                let then = self.branch()?;
                // `else` may follow on the next line.
                let save = self.pos;
                self.skip_newlines();
                let els = if self.eat_word("else") {
                    if self.is_word("if") { vec![self.stmt()?] } else { self.branch()? }
                } else {
                    self.pos = save;
                    Vec::new()
                };
                self.depth -= 1;
                Some(Stmt::If(c, then, els))
            }
            "send" => {
                self.bump();
                let msg = self.ident("a message name")?;
                let args = self.opt_args()?.map_or_else(Vec::new, |(args, _)| args);
                self.expect_word("to")?;
                let to = self.ident("an actor name")?;
                Some(Stmt::Send { msg, args, to, span: start.to(self.prev_span()) })
            }
            _ => {
                let lv = if self.peek_at(1) == Tok::Dot {
                    LValue::Chan(self.chanref()?)
                } else {
                    LValue::Local(self.ident("a name")?)
                };
                let op = match self.peek() {
                    Tok::Assign => None,
                    Tok::PlusAssign => Some(BinOp::Add),
                    Tok::MinusAssign => Some(BinOp::Sub),
                    Tok::StarAssign => Some(BinOp::Mul),
                    Tok::SlashAssign => Some(BinOp::Div),
                    _ => {
                        let msg =
                            format!("expected `=` in an assignment, found {}", self.describe());
                        let sp = self.span();
                        self.err(&msg, sp, "expected `=`");
                        return None;
                    }
                };
                self.bump();
                let e = self.expr()?;
                Some(Stmt::Assign(lv, op, e, start.to(self.prev_span())))
            }
        }
    }

    /// A `{ … }` block, or a single statement (as C and MEL allow after `if`).
    fn branch(&mut self) -> R<Vec<Stmt>> {
        self.skip_newlines_only();
        if self.peek() == Tok::LBrace { self.block() } else { Some(vec![self.stmt()?]) }
    }

    // ------------------------------------------------------------------ expressions

    fn expr(&mut self) -> R<Expr> {
        self.enter()?;
        let r = self.ternary();
        self.depth -= 1;
        r
    }

    fn ternary(&mut self) -> R<Expr> {
        let c = self.binary(0)?;
        if self.eat(Tok::Question) {
            let a = self.expr()?;
            self.expect(Tok::Colon, "`:`")?;
            let b = self.expr()?;
            let sp = c.span.to(b.span);
            return Some(Expr {
                kind: ExprKind::Cond(Box::new(c), Box::new(a), Box::new(b)),
                span: sp,
            });
        }
        Some(c)
    }

    fn binop(&self) -> Option<(BinOp, u8)> {
        Some(match self.peek() {
            Tok::OrOr => (BinOp::Or, 1),
            Tok::AndAnd => (BinOp::And, 2),
            Tok::Ident => match self.text() {
                "or" => (BinOp::Or, 1),
                "and" => (BinOp::And, 2),
                _ => return None,
            },
            Tok::EqEq => (BinOp::Eq, 3),
            Tok::Ne => (BinOp::Ne, 3),
            Tok::Lt => (BinOp::Lt, 4),
            Tok::Le => (BinOp::Le, 4),
            Tok::Gt => (BinOp::Gt, 4),
            Tok::Ge => (BinOp::Ge, 4),
            Tok::Plus => (BinOp::Add, 5),
            Tok::Minus => (BinOp::Sub, 5),
            Tok::Star => (BinOp::Mul, 6),
            Tok::Slash => (BinOp::Div, 6),
            Tok::Percent => (BinOp::Rem, 6),
            _ => return None,
        })
    }

    fn binary(&mut self, min: u8) -> R<Expr> {
        let mut lhs = self.unary()?;
        while let Some((op, prec)) = self.binop() {
            if prec <= min {
                break;
            }
            self.bump();
            self.enter()?;
            let rhs = self.binary(prec);
            self.depth -= 1;
            let rhs = rhs?;
            let sp = lhs.span.to(rhs.span);
            lhs = Expr { kind: ExprKind::Bin(op, Box::new(lhs), Box::new(rhs)), span: sp };
        }
        Some(lhs)
    }

    fn unary(&mut self) -> R<Expr> {
        let start = self.span();
        if self.eat(Tok::Minus) {
            self.enter()?;
            let e = self.unary();
            self.depth -= 1;
            let e = e?;
            let sp = start.to(e.span);
            return Some(match e.kind {
                ExprKind::Num(v) => Expr { kind: ExprKind::Num(-v), span: sp },
                k => {
                    Expr { kind: ExprKind::Neg(Box::new(Expr { kind: k, span: e.span })), span: sp }
                }
            });
        }
        if self.eat(Tok::Plus) {
            return self.unary();
        }
        if self.peek() == Tok::Bang || self.is_word("not") {
            self.bump();
            self.enter()?;
            let e = self.unary();
            self.depth -= 1;
            let e = e?;
            let sp = start.to(e.span);
            return Some(Expr { kind: ExprKind::Not(Box::new(e)), span: sp });
        }
        self.power()
    }

    fn power(&mut self) -> R<Expr> {
        let base = self.postfix()?;
        if self.eat(Tok::Caret) {
            self.enter()?;
            let e = self.unary();
            self.depth -= 1;
            let e = e?;
            let sp = base.span.to(e.span);
            return Some(Expr {
                kind: ExprKind::Bin(BinOp::Pow, Box::new(base), Box::new(e)),
                span: sp,
            });
        }
        Some(base)
    }

    fn postfix(&mut self) -> R<Expr> {
        let e = self.primary()?;
        if self.peek() == Tok::At {
            let at = self.bump();
            let ExprKind::Chan(c) = e.kind else {
                self.err(
                    "only a channel can be read at another frame",
                    e.span.to(at.span),
                    "not a channel",
                );
                return None;
            };
            let t = self.term()?;
            let sp = e.span.to(t.span);
            return Some(Expr { kind: ExprKind::At(c, Box::new(t)), span: sp });
        }
        Some(e)
    }

    /// A value without binary operators at its top: the items of space-separated lists.
    fn term(&mut self) -> R<Expr> {
        self.enter()?;
        let r = self.unary();
        self.depth -= 1;
        r
    }

    fn primary(&mut self) -> R<Expr> {
        let start = self.span();
        match self.peek() {
            Tok::Num(v) => {
                self.bump();
                Some(Expr { kind: ExprKind::Num(v), span: start })
            }
            Tok::Str => {
                self.bump();
                let raw = self.text_of(start);
                let inner = &raw[1..raw.len().saturating_sub(1).max(1)];
                Some(Expr { kind: ExprKind::Str(unescape(inner)), span: start })
            }
            Tok::LParen => {
                self.bump();
                self.enter()?;
                let first = self.expr();
                let first = match first {
                    Some(f) => f,
                    None => {
                        self.depth -= 1;
                        return None;
                    }
                };
                let mut items = vec![first];
                while self.eat(Tok::Comma) {
                    items.push(self.expr()?);
                }
                self.depth -= 1;
                if self.peek() != Tok::RParen {
                    let msg = format!("expected `)`, found {}", self.describe());
                    let sp = self.missing_at();
                    self.errors.push(ParseError {
                        message: msg,
                        span: sp,
                        label: "expected `)`".into(),
                        help: Some(format!("the `(` at {} is never closed", self.line_col(start))),
                    });
                    return None;
                }
                let end = self.bump().span;
                let sp = start.to(end);
                if items.len() == 1 {
                    let mut e = items.pop()?;
                    e.span = sp;
                    Some(e)
                } else {
                    Some(Expr { kind: ExprKind::Vector(items), span: sp })
                }
            }
            Tok::Ident => {
                let name = self.ident("a name")?;
                match name.name.as_str() {
                    "true" => return Some(Expr { kind: ExprKind::Num(1.0), span: start }),
                    "false" => return Some(Expr { kind: ExprKind::Num(0.0), span: start }),
                    _ => {}
                }
                if self.peek() == Tok::LParen {
                    self.bump();
                    let mut args = Vec::new();
                    while self.peek() != Tok::RParen {
                        args.push(self.expr()?);
                        if !self.eat(Tok::Comma) {
                            break;
                        }
                    }
                    if self.peek() != Tok::RParen {
                        let msg = format!("expected `)`, found {}", self.describe());
                        let sp = self.missing_at();
                        self.errors.push(ParseError {
                            message: msg,
                            span: sp,
                            label: "expected `)`".into(),
                            help: Some(format!("the `(` of `{}` is never closed", name.name)),
                        });
                        return None;
                    }
                    let end = self.bump().span;
                    return Some(Expr { kind: ExprKind::Call(name, args), span: start.to(end) });
                }
                if self.peek() == Tok::Dot && self.peek_at(1) == Tok::Ident {
                    self.bump();
                    let attr = self.ident("a channel name")?;
                    let sp = start.to(attr.span);
                    return Some(Expr {
                        kind: ExprKind::Chan(ChanRef { object: name, attr }),
                        span: sp,
                    });
                }
                Some(Expr { kind: ExprKind::Name(name.name), span: start })
            }
            _ => {
                let msg = format!("expected a value, found {}", self.describe());
                self.err(&msg, start, "expected a number, a name or `(`");
                None
            }
        }
    }

    fn line_col(&self, s: Span) -> String {
        let before = &self.src[..(s.start as usize).min(self.src.len())];
        let line = before.matches('\n').count() + 1;
        let col =
            before.rfind('\n').map_or(before.chars().count(), |i| before[i + 1..].chars().count())
                + 1;
        format!("line {line}, column {col}")
    }
}

fn unescape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut it = s.chars();
    while let Some(c) = it.next() {
        if c == '\\' {
            match it.next() {
                Some('n') => out.push('\n'),
                Some('t') => out.push('\t'),
                Some(o) => out.push(o),
                None => {}
            }
        } else {
            out.push(c);
        }
    }
    out
}

fn suggest_statement(word: &str) -> String {
    const WORDS: [&str; 22] = [
        "object",
        "camera",
        "actor",
        "set",
        "change",
        "key",
        "repeat",
        "let",
        "expression",
        "expr",
        "avar",
        "node",
        "output",
        "setup",
        "fps",
        "frames",
        "start",
        "end",
        "seed",
        "image",
        "background",
        "use",
    ];
    match crate::diag::closest(word, &WORDS) {
        Some(w) => format!("did you mean `{w}`?"),
        None => "statements start with `object`, `set`, `change`, `key`, `expression`, `actor`, … or `object.channel = …`".into(),
    }
}
