"""What the report page (:mod:`pipeline.results.report`) shows besides the tables: the
paper's figures and their captions, which rows each figure supports, the page's CSS and
its few lines of JavaScript.

The captions are the paper's own (``\\caption{...}`` of each ``figure`` environment of
``seed-paper.tex``, numbered in order), cleaned of LaTeX by :func:`captions_from_tex`;
the repository does not hold the paper, so they are kept here and
``tests/test_report.py`` checks them against the tex wherever it is at hand.
"""

from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class PaperFigure:
    """A figure file and what it shows: the paper's number, label and caption (``None``
    for the figures the paper does not have), the results rows it supports."""

    file: str
    title: str
    number: int | None
    label: str | None
    caption: str
    experiment: str | None = None  # the results rows of this experiment ...
    condition_prefix: str | None = None  # ... whose condition starts so (None: all)
    exclude_prefix: str | None = None  # ... or does not start so


FIGURES: tuple[PaperFigure, ...] = (
    PaperFigure("fig04_rewards", "rewards in simulation", 4, "fig:Accumulated Reward",
                "Reward comparison between the single-agent DQN and MADQN. The blue and orange "
                "lines indicate reward 1 and reward 2 for agent 1 and agent 2, respectively in "
                "MADQN while the green line indicates the reward in single agent DQN. The shaded "
                "area presents the standard deviation.", "sim_train"),
    PaperFigure("fig06_hw_training", "training on the robot", 6, "ex_15",
                "Point tracking error comparison under single-agent DQN and MADQN during "
                "off-policy training. The tracking target was (x=10 mm,y=10 mm) in task space "
                "coordinates.", "hw_train"),
    PaperFigure("fig07_trajectory", "trajectory tracking", 7, "ex_2",
                "Trajectory tracking results (with and without shielding scheme) for 3 shaped "
                "trajectories: (a) Circle, (b) Square, and (c) Infinity. Note that a 20 Hz "
                "tracking frequency was used.", "trajectory"),
    PaperFigure("fig08_payload_point", "payload point tracking", 8, "ex_3",
                "Point-tracking result under different external payloads: (a) Success rate and "
                "(b) performance defined in terms of rolling average tracking error.",
                "payload", condition_prefix="point/"),
    PaperFigure("fig09_payload_trajectory", "30 g trajectories", 9, "ex_3b",
                "Trajectories tracking results under 30 g external payloads: (a) Circle "
                "trajectory and (b) Square trajectory.", "payload", exclude_prefix="point/"),
    PaperFigure("fig10_foam", "soft obstacle", 10, "ex_4",
                "Point and trajectory tracking results under a soft obstacle constraint. The "
                "soft obstacle was in contact with the continuum manipulator throughout its "
                "trajectory (a) Point tracking results of three targets with 2D and 3D motion. "
                "(b) Trajectory tracking results of two predefined straight lines. Tracking "
                "started at (-15,10) mm and ended at (15,12) mm.", "foam"),
    PaperFigure("fig11_collision", "rigid collision", 11, "ex_5",
                "Trajectory tracking results under rigid collision: (a) Tracking results under "
                "MADQN with shielding where collision was applied at two periods during the "
                "trajectory following. (b) and (c) show the contact force and tracking error "
                "against time.", "collision"),
    PaperFigure("fig12_nitinol", "nitinol robot", 12, "ex_h",
                "(a) Circular trajectory and (b) square trajectory tracking results under a 10 g "
                "external payload of a miniature Nitinol-based continuum robot (shown in inset "
                "(c)).", "nitinol"),
    PaperFigure("fig_jacobian", "the twin's Jacobian against the CC model's", None, None,
                "Not in the paper: the twin's tip Jacobian (finite differences, noiseless) "
                "against the constant-curvature model's over the workspace, at each payload, "
                "the mechanism Sec. IV-D names for KMOC's errors."),
    PaperFigure("fig_step_response", "the tip's step response under the hung 30 g", None, None,
                "Not in the paper: the tip after a cable step with 30 g hung at it, in MuJoCo "
                "(the dynamic twin, the payload on a string and rigidly fixed) and on the "
                "quasi-static twin; overshoot, settling time and the swing frequency against "
                "its hand estimate."),
    PaperFigure("fig_shield_sensitivity", "shield sensitivity (K, beta)", None, None,
                "Not in the paper (it fixes K = 2 mm, beta = 0.1): the RMS error of the swept "
                "path against K, one line per beta; bars the range over seeds."),
    PaperFigure("fig_reproduced_vs_reported", "reproduced against reported", None, None,
                "Not in the paper: every positive reproduced number against the paper's, "
                "log-log, the factor-2 band shaded, bars the 95 % bootstrap CI; it supports "
                "every row of the reported numbers."),
)
FIGURE_FILES = tuple(f.file for f in FIGURES)
# the figure of each stage's claims when claims.csv names none (payload: by the claim text)
STAGE_FIGURE = {"sim_train": "fig04_rewards", "hw_train": "fig06_hw_training",
                "trajectory": "fig07_trajectory", "payload": "fig09_payload_trajectory",
                "foam": "fig10_foam", "collision": "fig11_collision",
                "nitinol": "fig12_nitinol", "shield_sweep": "fig_shield_sensitivity",
                "jacobian": "fig_jacobian", "dynamics": "fig_step_response",
                "tables": "fig_reproduced_vs_reported"}
# verdict word -> CSS class (the colour; the word is always shown beside it)
VERDICT_CLASS = {"holds": "good", "reproduced": "good", "deviates": "warn",
                 "inconclusive": "open", "contradicted": "bad"}


def _braced(text: str, start: int) -> tuple[str, int]:
    """The content of the brace group opening at ``text[start]`` and the index after it."""
    depth = 0
    for i in range(start, len(text)):
        if text[i] in "{}" and i > 0 and text[i - 1] == "\\":
            continue
        depth += {"{": 1, "}": -1}.get(text[i], 0)
        if depth == 0:
            return text[start + 1:i], i + 1
    raise ValueError("unbalanced braces in a caption")


def clean_tex(tex: str) -> str:
    """Caption text without LaTeX: colour switches, commands, braces and ties removed."""
    text = re.sub(r"\\color\{[^}]*\}", "", tex).replace("~", " ")
    text = re.sub(r"\\[a-zA-Z]+\*?", "", text)
    text = text.replace("{", "").replace("}", "").replace("$", "")
    return re.sub(r"\s+", " ", text).strip()


def captions_from_tex(tex: str) -> dict[str, tuple[int, str]]:
    """``label -> (figure number, caption)`` of every figure environment, in order."""
    out: dict[str, tuple[int, str]] = {}
    pattern = r"\\begin\{figure\*?\}(.*?)\\end\{figure\*?\}"
    for number, m in enumerate(re.finditer(pattern, tex, re.S), start=1):
        body = m.group(1)
        cap = re.search(r"\\caption\s*\{", body)
        label = re.search(r"\\label\{([^}]*)\}", body)
        text = clean_tex(_braced(body, cap.end() - 1)[0]) if cap else ""
        out[label.group(1) if label else f"#{number}"] = (number, text)
    return out


CSS = """
:root{--good:#1a7f37;--good-bg:#dafbe1;--warn:#9a6700;--warn-bg:#fff8c5;--open:#57606a;
--open-bg:#eaeef2;--bad:#cf222e;--bad-bg:#ffebe9;--line:#d0d7de;--link:#0969da}
*{box-sizing:border-box}
body{font:15px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;color:#1f2328;
margin:0 auto;max-width:1200px;padding:0 1.2rem 3rem}
h1{font-size:1.5rem;margin:1.2rem 0 .3rem}h2{font-size:1.2rem;margin-top:2rem;
border-bottom:1px solid var(--line);padding-bottom:.2rem}h3{font-size:1.05rem}
a{color:var(--link)}nav a{margin-right:.8rem}
.sub{color:#57606a;margin:.2rem 0 1rem}
.verdict{display:flex;gap:.8rem;flex-wrap:wrap;margin:1rem 0}
.count{border:2px solid;border-radius:8px;padding:.5rem 1rem;min-width:9rem}
.count b{font-size:1.8rem;display:block}
.good{color:var(--good);background:var(--good-bg);border-color:var(--good)}
.warn{color:var(--warn);background:var(--warn-bg);border-color:var(--warn)}
.open{color:var(--open);background:var(--open-bg);border-color:var(--open)}
.bad{color:var(--bad);background:var(--bad-bg);border-color:var(--bad)}
.v{font-weight:600;border:1px solid;border-radius:4px;padding:0 .35rem;white-space:nowrap}
table{border-collapse:collapse;width:100%;font-size:13px;margin:.5rem 0}
th,td{border:1px solid var(--line);padding:.25rem .4rem;vertical-align:top;text-align:left}
th{background:#f6f8fa}th.sort{cursor:pointer}th.sort:after{content:" \\2195";color:#8c959f}
th[aria-sort=ascending]:after{content:" \\2191"}th[aria-sort=descending]:after{content:" \\2193"}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
.filters{display:flex;gap:1rem;flex-wrap:wrap;align-items:center;margin:.5rem 0}
.shown{color:#57606a}
details{margin:.2rem 0}summary{cursor:pointer;color:var(--link)}
.quote{font-style:italic}
figure{margin:1.2rem 0;border:1px solid var(--line);border-radius:6px;padding:.8rem}
figure h3{margin:0 0 .5rem}figure img{max-width:100%;height:auto;display:block;margin:0 auto}
@media screen and (min-width:1000px){.pair{display:grid;grid-template-columns:minmax(0,1.5fr)
minmax(0,1fr);gap:1rem;align-items:start}.pair table{font-size:12px}}
figcaption{margin-top:.5rem}.here{color:#57606a}
.grid td{text-align:center;padding:.1rem;min-width:1.6rem}.grid td.name{text-align:left}
.grid th.vert{writing-mode:vertical-rl;transform:rotate(180deg);white-space:nowrap}
.grid td.good,.grid td.bad{font-weight:700}
.grid td.flip{outline:2px solid #1f2328;outline-offset:-2px}
.md li{margin:.2rem 0}code{background:#f6f8fa;padding:0 .2rem;border-radius:3px}
.kv th{width:14rem}
@media print{
 @page{size:A4;margin:12mm}
 body{font-size:10px;max-width:none;padding:0}
 nav,.filters,.noprint{display:none}
 *{-webkit-print-color-adjust:exact;print-color-adjust:exact}
 table{font-size:7.5px}th.sort:after{content:""}td{overflow-wrap:break-word}
 th,td{padding:.12rem .2rem}
 td.num{white-space:normal}.v{padding:0 .15rem}
 tr,figure,.count,li{break-inside:avoid}
 figure img{max-height:170mm;width:auto;max-width:100%}
 h2,h3{break-after:avoid}
 details summary{display:none}
 details::details-content{content-visibility:visible;display:block}
 .grid{font-size:6.5px}.grid td{min-width:0;padding:0}.grid td.name{width:22%}
 .grid th{padding:1px}.grid th.vert{font-size:6px}
 div[style*="overflow"]{overflow:visible!important}
 a{color:inherit;text-decoration:none}
}
"""

# sorting by a click on a header, filtering by the selects above a table
JS = """
function cellKey(td){var s=td.getAttribute('data-sort');var t=s===null?td.textContent:s;
 var n=parseFloat(t);return isNaN(n)||!/^\\s*[-+]?[0-9.]/.test(t)?[1,t.toLowerCase()]:[0,n];}
document.querySelectorAll('th.sort').forEach(function(th){th.addEventListener('click',function(){
 var table=th.closest('table'),body=table.tBodies[0];
 var i=Array.prototype.indexOf.call(th.parentNode.children,th);
 var asc=th.getAttribute('aria-sort')!=='ascending';
 table.querySelectorAll('th.sort').forEach(function(o){o.removeAttribute('aria-sort');});
 th.setAttribute('aria-sort',asc?'ascending':'descending');
 var rows=Array.prototype.slice.call(body.rows);
 rows.sort(function(a,b){var x=cellKey(a.cells[i]),y=cellKey(b.cells[i]);
  var c=x[0]-y[0]||(x[1]<y[1]?-1:x[1]>y[1]?1:0);return asc?c:-c;});
 rows.forEach(function(r){body.appendChild(r);});});});
function applyFilters(id){var table=document.getElementById(id),n=0;
 var sel=document.querySelectorAll('select[data-table="'+id+'"]');
 Array.prototype.forEach.call(table.tBodies[0].rows,function(r){var ok=true;
  sel.forEach(function(s){var v=s.value,k=s.getAttribute('data-key');
   if(v&&(' '+(r.getAttribute('data-'+k)||'')+' ').indexOf(' '+v+' ')<0)ok=false;});
  r.hidden=!ok;if(ok)n++;});
 var out=document.getElementById(id+'-shown');
 if(out)out.textContent=n+' of '+table.tBodies[0].rows.length+' rows shown';}
document.querySelectorAll('select[data-table]').forEach(function(s){
 s.addEventListener('change',function(){applyFilters(s.getAttribute('data-table'));});});
document.querySelectorAll('table[id]').forEach(function(t){if(document.querySelector(
 'select[data-table="'+t.id+'"]'))applyFilters(t.id);});
"""

# What only the host that ran knows (its commit, machine, clock, the measured compute) is
# in host.js beside the page (untracked; pipeline.results.report_io.split_host), so that
# the tracked page is the same on every host; this script fills it in where it is present.
HOST_SECTION = ('<section id="host"><h2>This host\'s run</h2><p id="host-run">Not on this '
                "checkout: <code>make figures</code> writes <code>figures/host.js</code> "
                "(not tracked: no two hosts share it) with the commit, machine and clock of "
                "the run here and its measured-compute readings.</p></section>")
HOST_JS = """
(function(){var h=window.HOST_RUN;if(!h)return;var f=h.facts||{};
 document.querySelectorAll('[data-host]').forEach(function(e){
  var v=f[e.getAttribute('data-host')];if(v)e.textContent=v;});
 document.querySelectorAll('#provenance table.kv th').forEach(function(th){
  var v=f[th.textContent];if(v&&th.nextElementSibling)th.nextElementSibling.textContent=v;});
 document.querySelectorAll('#provenance table:not(.kv) tbody tr').forEach(function(tr){
  var s=(h.stages||{})[tr.cells[0].textContent];
  if(s){tr.cells[2].textContent=s.computed;tr.cells[4].textContent=s.note;}});
 var p=document.getElementById('host-run');if(!p)return;
 var num=function(x){return typeof x!=='number'?(x===null?'-':String(x))
  :Number.isInteger(x)?String(x):x.toPrecision(3);};
 var t=document.createElement('table'),head=t.createTHead().insertRow();
 ['statement','verdict','effect [95% CI]','seeds','detail'].forEach(function(c){
  var th=document.createElement('th');th.textContent=c;head.appendChild(th);});
 var b=t.createTBody();(h.claims||[]).forEach(function(c){var r=b.insertRow();
  [c.claim,c.verdict,num(c.effect)+' ['+num(c.margin_low)+', '+num(c.margin_high)+']',
   num(c.n_seeds),c.detail].forEach(function(v){r.insertCell().textContent=v;});});
 p.textContent='The run on '+(f.host||'this host')+' ('+(f.commit||'')+'); its second '
  +'readings on the measured compute (the loop\\'s wall clock), not counted, which no two '
  +'hosts share (figures/host.csv):';p.parentNode.appendChild(t);})();
"""
