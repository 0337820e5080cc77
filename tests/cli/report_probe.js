// Injected into a copy of report.html by test_report_html.sh: measures the page after layout and hands
// what it found, as JSON, to the page that holds it in an iframe of the width under test (headless
// Chromium's window is at least 500 px wide), which writes it into its DOM for chromium --dump-dom.
addEventListener('load', () => {
  const text = e => (e.textContent || '').trim();
  const cells = [...document.querySelectorAll('td, th')];
  const plots = [...document.querySelectorAll('svg.plot')];
  const pics = [...document.querySelectorAll('figure.pic')];
  const found = {
    width: window.innerWidth,
    scroll_width: document.documentElement.scrollWidth,
    body_scroll_width: document.body.scrollWidth,
    summary: !!document.querySelector('#summary h1') && !!document.querySelector('#verdict'),
    lede: text(document.querySelector('#summary .lede') || document.body),
    tissues: [...document.querySelectorAll('#outputs table.tissues tbody tr')].map(r => ({
      name: text(r.cells[0]), voxels: text(r.cells[1]), swatch: !!r.querySelector('.swatch')})),
    checks: [...document.querySelectorAll('#quality table.checks tbody tr:not(.group)')].map(r => ({
      measure: text(r.cells[0]), mark: text(r.cells[3]), cls: r.className})),
    total: text(document.querySelector('#time .total') || document.body),
    time_chart_bars: document.querySelectorAll('#time-chart rect.bar').length,
    plots: plots.map(s => ({label: s.getAttribute('aria-label'), points: +s.getAttribute('data-points'),
                            shapes: s.querySelectorAll('path.series, rect.bar, circle').length,
                            width: s.getBoundingClientRect().width})),
    // Anything sticking out of its summary card (the page may still fit the window).
    card_overflow: [...document.querySelectorAll('.card')].flatMap(card => {
      const right = card.getBoundingClientRect().right;
      return [...card.querySelectorAll('*')].filter(e => e.getBoundingClientRect().right > right + 1)
                                            .map(e => card.id + ' ' + e.tagName + ': ' + text(e).slice(0, 30));
    }).slice(0, 5),
    json_cells: cells.filter(c => /^[\[{]/.test(text(c))).map(c => text(c).slice(0, 80)),
    stages: [...document.querySelectorAll('table.stages tr[data-stage]')].map(r => r.dataset.stage),
    pictures: pics.map(f => ({src: f.querySelector('img') ? f.querySelector('img').getAttribute('src') : null,
                              swatches: f.querySelectorAll('.legend .swatch').length,
                              scale_ticks: f.querySelectorAll('.legend svg.legend-scale text.tick').length})),
  };
  // Then with every details element open: the folded numbers must fit too.
  document.querySelectorAll('details').forEach(d => { d.open = true; });
  found.details = document.querySelectorAll('details').length;
  found.open_scroll_width = document.documentElement.scrollWidth;
  found.wide = [...document.querySelectorAll('main *')].filter(e => e.getBoundingClientRect().right > window.innerWidth + 1)
                   .slice(0, 5).map(e => e.tagName + '.' + e.className + ': ' + text(e).slice(0, 40));
  parent.postMessage(JSON.stringify(found), '*');
});
