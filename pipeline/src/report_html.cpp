// report.html: the page around the sections (report_sections.h), its style sheet and its writing.
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/pipeline/run_report.h>

#include <string>

#include "html_text.h"
#include "report_sections.h"

namespace hewmesh::pipeline {

namespace {

// One style sheet for screen (1280 px down to a phone, nothing wider than the window) and print (the
// summary, stages, plots and pictures; the folded numbers stay in report.json).
constexpr const char* kStyle = R"css(
:root{--fg:#1c2230;--muted:#5d6675;--line:#d8dde5;--card:#f5f7fa;--pass:#17803a;--short:#b42318;--accent:#2f6fd0}
*{box-sizing:border-box}
html{-webkit-text-size-adjust:100%}
body{margin:0;color:var(--fg);background:#fff;font:15px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,"DejaVu Sans",sans-serif;overflow-wrap:break-word}
main{max-width:1240px;margin:0 auto;padding:14px 20px 40px}
h1{font-size:1.45rem;margin:.1em 0 .15em;line-height:1.2}
h2{font-size:1.08rem;margin:0 0 .5em}
section>h2{font-size:1.2rem;margin:1.4em 0 .6em;padding-top:.4em;border-top:1px solid var(--line)}
.input-name{font-family:ui-monospace,"DejaVu Sans Mono",monospace;font-size:.92em}
.lede{margin:.1em 0 .35em;font-size:1.02rem}
.verdict{display:inline-block;margin:.1em 0 .7em;padding:.25em .7em;border-radius:6px;font-weight:600;border:1px solid var(--line)}
.verdict.pass{color:var(--pass);background:#eaf6ee;border-color:#b6dfc3}
.verdict.short{color:var(--short);background:#fdeeec;border-color:#f3c0b9}
.cards{display:grid;grid-template-columns:repeat(auto-fit,minmax(min(100%,340px),1fr));gap:12px;align-items:start}
@media (min-width:1100px){.cards{grid-template-columns:1fr 1.15fr 1fr}}
.card{background:var(--card);border:1px solid var(--line);border-radius:8px;padding:10px 12px;min-width:0}
table{border-collapse:collapse;width:100%}
th,td{padding:3px 6px;text-align:left;vertical-align:top;border-bottom:1px solid var(--line)}
thead th{font-size:.82rem;color:var(--muted);font-weight:600}
.num{text-align:right;font-variant-numeric:tabular-nums}
td.num{white-space:nowrap}
tr.group th{padding-top:.5em;font-size:.85rem;text-transform:uppercase;letter-spacing:.04em;color:var(--muted)}
tr.background td{color:var(--muted)}
td.mark{white-space:nowrap;font-weight:600}
tr.pass td.mark{color:var(--pass)}
tr.short td{color:var(--short)}
.swatch{display:inline-block;width:.95em;height:.95em;border-radius:3px;vertical-align:-.12em;margin-right:.45em;border:1px solid #0004;-webkit-print-color-adjust:exact;print-color-adjust:exact}
.swatch.none{background:repeating-linear-gradient(45deg,#fff 0 3px,#ccd 3px 5px)}
ul.meshes{margin:.6em 0 0;padding-left:1.1em}
.total{font-size:1.9rem;font-weight:700;margin:0;line-height:1.1}
.total small{font-size:.9rem;font-weight:400;color:var(--muted)}
.note{color:var(--muted);font-size:.85rem;margin:.4em 0 0}
small{color:var(--muted)}
code{font-family:ui-monospace,"DejaVu Sans Mono",monospace;font-size:.9em}
figure{margin:0}
figcaption{font-weight:600;margin:0 0 .3em}
svg.plot{display:block;width:100%;height:auto}
svg text{font-family:system-ui,"DejaVu Sans",sans-serif}
svg .tick{font-size:11px;fill:#4a5260}
svg .label{font-size:12px;fill:#30363f}
svg .row-label{font-size:12px;fill:#1c2230}
svg .bar-text,svg .legend-text{font-size:11px;fill:#30363f}
svg .bound-text{font-size:11px;fill:var(--short)}
svg .grid{stroke:#e6e9ee}
svg .axis,svg .tickmark{stroke:#7a8291}
svg .bound{stroke:var(--short);stroke-dasharray:4 3;stroke-width:1.3}
svg .series{stroke-width:2}
svg path.series:not(.filled){fill:none}
svg .series.filled{fill-opacity:.22;stroke-width:1.6}
.card .chart{margin-top:.4em}
.plots{display:grid;grid-template-columns:repeat(auto-fit,minmax(min(100%,460px),1fr));gap:18px 22px}
.plot-figure{min-width:0}
table.stages>tbody>tr>td{font-size:.92rem}
table.stages>tbody>tr>td:nth-child(2){white-space:nowrap}
details{margin:.3em 0 0}
details summary{cursor:pointer;color:var(--accent);font-size:.85rem}
table.kv{margin:.3em 0 .2em;font-size:.82rem}
table.kv th{font-weight:500;color:var(--muted);width:1%;white-space:nowrap}
table.kv table.kv{margin:0}
table.kv th,table.kv td{overflow-wrap:anywhere}
.pictures{display:grid;grid-template-columns:repeat(auto-fit,minmax(min(100%,520px),1fr));gap:20px}
.pic img{display:block;max-width:100%;height:auto;border:1px solid var(--line);background:#111}
.pic figcaption{margin:.4em 0 .2em}
.legend p{margin:.2em 0;font-size:.9rem}
ul.legend-list{list-style:none;margin:0;padding:0;display:flex;flex-wrap:wrap;gap:.2em 1.2em}
svg.legend-scale{display:block;width:100%;max-width:360px;height:auto}
.missing{padding:2em;border:1px dashed var(--line);color:var(--muted)}
footer{margin-top:2em;color:var(--muted);font-size:.85rem}
@media (max-width:640px){
  body{font-size:14px}
  main{padding:10px 10px 30px}
  h1{font-size:1.2rem}
  td.num,table.stages>tbody>tr>td:nth-child(2),table.kv th{white-space:normal}
  th,td{padding:3px 4px}
}
@media print{
  body{font-size:9.5pt}
  main{max-width:none;padding:0}
  .cards{grid-template-columns:repeat(2,minmax(0,1fr))}
  .plots{grid-template-columns:1fr 1fr}
  .pictures{grid-template-columns:1fr 1fr}
  figure,tr{break-inside:avoid}
  #time{grid-column:1/-1}
  #time .chart{max-width:300px}
  section>h2{break-after:avoid}
  details{display:none}
  a{color:inherit;text-decoration:none}
  .verdict,.swatch,svg{-webkit-print-color-adjust:exact;print-color-adjust:exact}
}
)css";

std::string page(const nlohmann::json& r, const std::filesystem::path& dir) {
  const report::Model m = report::read_model(r);
  std::string title = "hewmesh report";
  if (!m.input_name.empty()) title += ": " + m.input_name;
  std::string h = "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
                  "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>" +
                  html::escape(title) + "</title>\n<style>" + kStyle + "</style>\n</head><body><main>\n";
  h += report::summary_section(m);
  h += report::stages_section(m, r);
  h += report::plots_section(m, r);
  h += report::pictures_section(m, r, dir);
  h += "<footer>hewmesh " + html::escape(m.version.empty() ? "?" : m.version);
  if (!m.device.empty()) h += ", device " + html::escape(m.device);
  if (!m.input_path.empty()) h += "; input <code>" + html::escape(m.input_path) + "</code>";
  h += "; every number here is in <code>report.json</code> beside this page.</footer>\n</main></body></html>\n";
  return h;
}

}  // namespace

void write_report_html(const nlohmann::json& report, const std::filesystem::path& file) {
  const std::string text = page(report, file.parent_path());
  io::write_atomic(file, [&](std::ostream& out) { out << text; });
}

}  // namespace hewmesh::pipeline
