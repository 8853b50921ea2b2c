// The offline report of a run (docs/report.md): facts, graphs (EroCharts) and the 3D replays
// of chosen generations' bests (EroReplay). EroReport.mount(element, run, replays).
(function (global) {
  'use strict';

  const element = (tag, className, text) => global.EroReplay.element(tag, className, text);

  function section(root, title, note) {
    const s = element('section', 'ero-section');
    s.appendChild(element('h2', '', title));
    if (note) s.appendChild(element('p', 'ero-note', note));
    root.appendChild(s);
    return s;
  }

  function chartBox(parent, tall) {
    const box = element('div', tall === 'square' ? 'ero-chart ero-chart-square'
                              : tall ? 'ero-chart ero-chart-tall' : 'ero-chart');
    const canvas = element('canvas');
    box.appendChild(canvas);
    parent.appendChild(box);
    return canvas;
  }

  function compatibilityNote(map, what) {
    return 'The compatibility distance between every two individuals of ' + what + ' (generation ' +
      map.generation + '), ordered by species (Fig. 2.16): black is 0, bright green 1; a species ' +
      'is a dark square on the diagonal.' + (map.species.length < map.population
        ? ' ' + map.species.length + ' of its ' + map.population + ' individuals, evenly chosen.' : '');
  }

  // The map's own numbers, for the browser tests: its rows, cells and largest diagonal value.
  function compatibilityTest(chart) {
    const cells = chart.data.datasets[0].data;
    const rows = Math.round(Math.sqrt(cells.length));
    let diagonal = 0, largest = 0;
    for (const c of cells) {
      if (c.x === c.y) diagonal = Math.max(diagonal, c.v);
      largest = Math.max(largest, c.v);
    }
    return {rows: rows, cells: cells.length, diagonal: diagonal, largest: largest};
  }

  function mount(root, run, replays) {
    root.textContent = '';
    root.className = 'ero-report';
    root.appendChild(element('h1', '', run.name + ': ERO report'));
    const facts = element('dl', 'ero-facts');
    for (const [name, value] of run.facts) {
      facts.appendChild(element('dt', '', name));
      facts.appendChild(element('dd', '', value));
    }
    root.appendChild(facts);
    const spec = element('details', 'ero-spec');
    spec.appendChild(element('summary', '', 'the spec as run'));
    spec.appendChild(element('pre', '', run.spec));
    root.appendChild(spec);

    // Charts are drawn when they come into view (a 300 x 150 run has 45 000 marks per scatter
    // chart); drawAll() draws the rest at once.
    const charts = {};
    const drawn = {};  // when each chart was drawn, ms since the page began to load
    const pending = new Map();
    const observer = 'IntersectionObserver' in global ? new IntersectionObserver((entries) => {
      for (const entry of entries) {
        if (entry.isIntersecting && pending.has(entry.target)) pending.get(entry.target)();
      }
    }, {rootMargin: '300px'}) : null;
    function lazy(name, canvas, create) {
      const draw = () => {
        if (!pending.has(canvas)) return;
        pending.delete(canvas);
        if (observer) observer.unobserve(canvas);
        charts[name] = create(canvas);
        drawn[name] = global.performance ? Math.round(global.performance.now()) : 0;
      };
      pending.set(canvas, draw);
      if (observer) observer.observe(canvas); else draw();
    }
    function drawAll() {
      for (const draw of [...pending.values()]) draw();
    }
    lazy('fitness', chartBox(section(root, 'Fitness',
      'Every individual is a faint red mark (thesis Fig. 2.17); species show as strands. ' +
      'Blue: the best of each generation; dashed: the best found so far; green: the best at ' +
      'the integration check\'s finer step (robustness.csv, docs/physics.md).'), true),
      (c) => EroCharts.fitness(c, run));
    if (run.morphology) {
      lazy('morphology', chartBox(section(root, 'Bodies',
        'The best\'s parts and the mean (left), and the shares of the population (right) that ' +
        'are rotors (a joint turned one way by more than a turn), undulating swimmers (a ' +
        'travelling wave along two joints or more), use reflection or recursion, and hold the ' +
        'commonest part count (docs/data.md).')),
        (c) => EroCharts.morphology(c, run));
    }
    lazy('speciation', chartBox(section(root, 'Species',
      'Each row is a generation (the first at the top), the population split into its ' +
      'species (Fig. 2.18), each in its own grey; new species appear on the right.'), true),
      (c) => EroCharts.speciation(c, run));
    if (run.compatibility) {
      lazy('compatibility', chartBox(section(root, 'Compatibility map',
        compatibilityNote(run.compatibility, 'the final population')), 'square'),
        (c) => EroCharts.compatibility(c, run.compatibility));
    }
    lazy('coverage', chartBox(section(root, 'Behaviour coverage',
      'The 1 m cells holding some individual\'s final position, counted over the run so far (4.3).')),
      (c) => EroCharts.coverage(c, run));
    const positions = section(root, 'Final positions',
      'Every individual\'s final centre of mass (Fig. 4.6), coloured by when it lived: from above ' +
      '(x, y) and from the side (x, z).');
    const pair = element('div', 'ero-pair');
    positions.appendChild(pair);
    lazy('top', chartBox(pair), (c) => EroCharts.positions(c, run, 'x', 'y'));
    lazy('side', chartBox(pair), (c) => EroCharts.positions(c, run, 'x', 'z'));

    let player = null;
    if (replays.length) {
      const side = !!replays[0].data.replay.target || replays[0].data.replay.floor;
      lazy('trajectories', chartBox(section(root, 'Trajectories',
        'The centre of mass of each replayed creature during its test (Fig. 4.3), ' +
        (side ? 'from the side (x, z).' : 'from above (x, y).'))),
        (c) => EroCharts.trajectories(c, replays, 'x', side ? 'z' : 'y'));
      const s = section(root, 'Replays', 'The best creature of each of these generations, ' +
        'simulated again as the run evaluated it.');
      const choose = element('select', 'ero-choose');
      replays.forEach((r, i) => {
        const result = r.data.replay.result || {};
        const option = element('option', '', 'generation ' + r.generation + ': fitness ' +
          Number(result.fitness || 0).toPrecision(5));
        option.value = String(i);
        choose.appendChild(option);
      });
      s.appendChild(choose);
      const stage = element('div', 'ero-replay ero-stage');
      s.appendChild(stage);
      const show = (i) => {
        if (player) player.destroy();
        player = EroReplay.mount(stage, replays[i].data);
      };
      choose.addEventListener('change', () => show(Number(choose.value)));
      choose.value = String(replays.length - 1);
      // Like the charts, the player (a WebGL context) is made when it comes into view.
      lazy('replay', stage, () => { if (!player) show(Number(choose.value)); });
    }

    // What the browser tests read back: the charts' own numbers, and the replay's self-test.
    function selfTest(errors) {
      const ys = (chart, i) => chart.data.datasets[i].data.map((p) => p.y);
      const loaded = global.performance ? global.performance.now() : 0;
      const inView = Object.assign({}, drawn);
      drawAll();
      // The fitness graph's marks: the datasets of every individual, one a shade.
      const marks = charts.fitness.data.datasets.filter((d) => d.label === 'every individual');
      const robust = charts.fitness.data.datasets.find((d) => d.label.indexOf('check') >= 0);
      return {
        load_ms: loaded,
        drawn_in_view_ms: inView,
        fitness: {points: marks.reduce((t, d) => t + d.data.reduce((u, m) => u + m.n, 0), 0),
                  marks: marks.reduce((t, d) => t + d.data.length, 0),
                  best: ys(charts.fitness, 1), best_so_far: ys(charts.fitness, 2),
                  mean: ys(charts.fitness, 3), robust: robust.data.map((p) => p.y)},
        morphology: charts.morphology ? {best_parts: ys(charts.morphology, 0),
                                         rotors: ys(charts.morphology, 2)} : null,
        speciation: {rows: charts.speciation.data.labels.length,
                     species: charts.speciation.data.datasets.length,
                     totals: charts.speciation.data.labels.map((_, g) =>
                       charts.speciation.data.datasets.reduce((sum, d) => sum +
                         d.data.reduce((t, p) => t + (p.y === g ? p.x : 0), 0), 0))},
        coverage: ys(charts.coverage, 0),
        positions: charts.top.data.datasets.reduce((sum, d) => sum + d.data.length, 0),
        compatibility: charts.compatibility ? compatibilityTest(charts.compatibility) : null,
        replays: replays.length,
        replay: player ? player.selfTest([]) : null,
        errors: errors || [],
      };
    }
    return {charts: charts, drawAll: drawAll, selfTest: selfTest};
  }

  global.EroReport = {mount: mount, compatibilityNote: compatibilityNote,
                      compatibilityTest: compatibilityTest};
})(typeof window !== 'undefined' ? window : this);
