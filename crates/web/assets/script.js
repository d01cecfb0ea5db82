// The live script editor: a textarea over a highlight layer that marks each error at its
// line and column (from the script crate's diagnostics), and a list of the messages.

function esc(s) { return s.replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;'); }

// Byte offset of (line, column) (1-based, columns in characters) in text.
function offset(text, line, col) {
  let i = 0;
  for (let l = 1; l < line; l++) { const n = text.indexOf('\n', i); if (n < 0) return text.length; i = n + 1; }
  return Math.min(text.length, i + col - 1);
}

export class ScriptEditor {
  constructor(textarea, highlight, list, onChange) {
    this.ta = textarea; this.hl = highlight; this.list = list;
    this.diags = [];
    textarea.addEventListener('input', () => { this.paint(); onChange(textarea.value); });
    textarea.addEventListener('scroll', () => { highlight.scrollTop = textarea.scrollTop; highlight.scrollLeft = textarea.scrollLeft; });
    textarea.addEventListener('keydown', (e) => {
      if (e.key === 'Tab') { e.preventDefault(); document.execCommand('insertText', false, '  '); }
    });
  }

  get text() { return this.ta.value; }

  set text(t) {
    if (this.ta.value !== t) {
      const s = this.ta.selectionStart;
      this.ta.value = t;
      this.ta.selectionStart = this.ta.selectionEnd = Math.min(s, t.length);
    }
    this.paint();
  }

  setDiagnostics(diags) {
    this.diags = diags.filter((d) => d.in_main_file !== false);
    this.list.replaceChildren(...this.diags.map((d) => {
      const li = document.createElement('li');
      li.className = 'diag';
      li.textContent = `${d.line}:${d.column}: ${d.message}${d.label ? ' — ' + d.label : ''}`;
      li.addEventListener('click', () => {
        const o = offset(this.ta.value, d.line, d.column);
        this.ta.focus(); this.ta.selectionStart = o; this.ta.selectionEnd = offset(this.ta.value, d.end_line, d.end_column);
      });
      return li;
    }));
    this.paint();
  }

  paint() {
    const t = this.ta.value;
    const marks = this.diags.map((d) => {
      const a = offset(t, d.line, d.column);
      let b = offset(t, d.end_line || d.line, d.end_column || d.column + 1);
      if (b <= a) b = Math.min(t.length, a + 1);
      return [a, b, d];
    }).sort((x, y) => x[0] - y[0]);
    let html = '', i = 0;
    for (const [a, b, d] of marks) {
      if (a < i) continue;
      html += esc(t.slice(i, a)) + `<mark class="err" title="${esc(d.message)}">${esc(t.slice(a, b) || ' ')}</mark>`;
      i = b;
    }
    html += esc(t.slice(i)) + '\n';
    this.hl.innerHTML = html;
  }
}
