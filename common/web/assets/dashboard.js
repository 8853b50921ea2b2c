// The live dashboard (docs/dashboard.md): the server's projects and workers, and the graphs of
// the chosen project, kept current by server-sent events (/api/events). EroDashboard.mount(el).
(function (global) {
  'use strict';

  const element = (tag, className, text) => global.EroReplay.element(tag, className, text);

  const params = new URLSearchParams(global.location.search);
  const token = params.get('token') || '';
  function api(path) {
    if (!token) return path;
    return path + (path.indexOf('?') >= 0 ? '&' : '?') + 'token=' + encodeURIComponent(token);
  }
  async function getJson(path) {
    const response = await fetch(api(path));
    const body = await response.json();
    if (!response.ok) throw new Error(path + ': ' + (body.error || response.status));
    return body;
  }

  const STATES = {PROJECT_RUNNING: 'running', PROJECT_PAUSED: 'paused',
                  PROJECT_FINISHED: 'finished', PROJECT_FAILED: 'failed', PROJECT_REMOVED: 'removed'};

  function duration(seconds) {
    seconds = Math.round(Number(seconds) || 0);
    const h = Math.floor(seconds / 3600), m = Math.floor(seconds / 60) % 60, s = seconds % 60;
    return (h ? h + ' h ' : '') + (h || m ? m + ' min ' : '') + s + ' s';
  }

  function mount(root) {
    root.textContent = '';
    root.className = 'ero-report ero-dashboard';
    const header = element('div', 'ero-head');
    header.appendChild(element('h1', '', 'ERO dashboard'));
    const connection = element('span', 'ero-connection', 'connecting');
    header.appendChild(connection);
    root.appendChild(header);
    const problem = element('p', 'ero-stop');
    problem.hidden = true;
    root.appendChild(problem);

    root.appendChild(element('h2', '', 'Projects'));
    const projectsTable = element('table', 'ero-table');
    root.appendChild(projectsTable);
    root.appendChild(element('h2', '', 'Workers'));
    const workersTable = element('table', 'ero-table');
    root.appendChild(workersTable);
    const detail = element('div', 'ero-detail');
    root.appendChild(detail);
    const replayBox = element('section', 'ero-section');
    replayBox.hidden = true;
    root.appendChild(replayBox);

    const state = {projects: [], selected: null, charts: {}, shown: [], loading: false,
                   again: false, lastWorkers: 0, serverMs: 0, errors: [],
                   replay: {project: null, player: null, asked: null, shown: null, test: null,
                            finished: -1, run: null}};

    function table(t, head, rows, onClick) {
      t.textContent = '';
      const tr = element('tr');
      for (const h of head) tr.appendChild(element('th', '', h));
      t.appendChild(tr);
      for (const row of rows) {
        const r = element('tr');
        for (const cell of row.cells) {
          const td = element('td');
          if (cell instanceof Node) td.appendChild(cell); else td.textContent = cell;
          r.appendChild(td);
        }
        if (onClick) {
          r.className = row.id === state.selected ? 'ero-selected' : 'ero-clickable';
          r.addEventListener('click', () => onClick(row.id));
        }
        t.appendChild(r);
      }
      if (!rows.length) {
        const r = element('tr');
        const td = element('td', 'ero-note', 'none');
        td.colSpan = head.length;
        r.appendChild(td);
        t.appendChild(r);
      }
    }

    function progress(done, total) {
      const bar = element('progress');
      bar.max = Math.max(1, total);
      bar.value = Math.min(done, total);
      return bar;
    }

    function showProjects() {
      table(projectsTable, ['id', 'name', 'state', 'generation', 'progress', 'best', 'best so far',
                            'tasks in flight / queued', 'workers', 'runtime', 'alarms'],
        state.projects.map((p) => ({id: Number(p.id), cells: [
          String(p.id), p.name, STATES[p.state] || p.state,
          p.generation + ' of ' + p.generations, progress(p.generation, p.generations),
          p.last ? Number(p.last.best_fitness).toFixed(3) : '-',
          p.last ? Number(p.last.best_so_far).toFixed(3) : '-',
          p.tasks_in_flight + ' / ' + p.tasks_queued, String(p.workers),
          duration(p.runtime_seconds),
          // The integration check's alarms (docs/physics.md): bests whose distance a finer
          // integration does not keep.
          p.alarms ? p.alarms + ': ' + p.last_alarm : '0']})),
        (id) => { state.selected = id; showProjects(); loadProject(); });
    }

    // The replay of a generation's best, recorded by a worker on request (docs/dashboard.md):
    // the last finished generation's when a project is chosen, any other on demand. It stays
    // while the graphs are drawn again.
    function replayControls(id, run) {
      const r = state.replay;
      const finished = run.generations.generation.length - 1;
      if (r.project === id && r.finished === finished) return;
      const first = r.project !== id;
      r.finished = finished;
      if (first) {
        if (r.player) r.player.destroy();
        Object.assign(r, {project: id, player: null, asked: null, shown: null, test: null, run: run});
        replayBox.textContent = '';
        replayBox.appendChild(element('h2', '', 'Replay'));
        replayBox.appendChild(element('p', 'ero-note', 'The best creature of a generation, ' +
          'simulated again by a worker as the run evaluated it.'));
        const row = element('div', 'ero-controls');
        r.generation = element('select', 'ero-choose');
        r.environment = element('select', 'ero-choose');
        (run.environments || ['water']).forEach((name, i) => {
          const option = element('option', '', name);
          option.value = String(i);
          r.environment.appendChild(option);
        });
        r.environment.hidden = (run.environments || []).length < 2;
        const show = element('button', '', 'show');
        show.addEventListener('click', () => askReplay(id, Number(r.generation.value),
                                                       Number(r.environment.value)));
        r.status = element('span', 'ero-note');
        row.appendChild(r.generation);
        row.appendChild(r.environment);
        row.appendChild(show);
        row.appendChild(r.status);
        replayBox.appendChild(row);
        r.stage = element('div', 'ero-replay ero-stage');
        replayBox.appendChild(r.stage);
      }
      replayBox.hidden = finished < 0;
      const chosen = r.generation.value;
      r.generation.textContent = '';
      const best = run.generations.best_fitness || [];
      for (let g = finished; g >= 0; --g) {
        const option = element('option', '', 'generation ' + g + ': best ' +
          Number(best[g] || 0).toPrecision(5));
        option.value = String(g);
        r.generation.appendChild(option);
      }
      if (chosen !== '' && Number(chosen) <= finished) r.generation.value = chosen;
      if (first && finished >= 0) askReplay(id, finished, 0);
    }

    async function askReplay(id, generation, environment) {
      const r = state.replay;
      const asked = {project: id, generation: generation, environment: environment};
      r.asked = asked;
      r.status.textContent = 'waiting for a worker to record generation ' + generation + '\u2026';
      try {
        const data = await getJson('/api/projects/' + id + '/replay?generation=' + generation +
                                   '&environment=' + environment);
        if (r.asked !== asked) return;  // another was asked for meanwhile
        if (r.player) r.player.destroy();
        r.player = EroReplay.mount(r.stage, data);
        r.shown = asked;
        r.status.textContent = '';
        if (test) r.test = Object.assign({generation: generation}, r.player.selfTest([]));
      } catch (e) {
        if (r.asked === asked) r.status.textContent = String(e.message || e);
      }
      writeSelfTest();
    }

    async function showWorkers() {
      try {
        const body = await getJson('/api/workers');
        table(workersTable, ['id', 'name', 'threads', 'tasks in flight', 'tasks done',
                             'connected', 'last seen'],
          body.workers.map((w) => ({cells: [String(w.id), w.name, String(w.threads),
            String(w.tasks_in_flight), String(w.tasks_done), duration(w.connected_seconds),
            Number(w.idle_seconds).toFixed(1) + ' s ago']})));
      } catch (e) {
        report(e);
      }
    }

    function report(e) {
      problem.hidden = false;
      problem.textContent = String(e.message || e);
    }

    function section(title, note, tall) {
      const s = element('section', 'ero-section');
      s.appendChild(element('h2', '', title));
      if (note) s.appendChild(element('p', 'ero-note', note));
      const box = element('div', tall === 'square' ? 'ero-chart ero-chart-square'
                                : tall ? 'ero-chart ero-chart-tall' : 'ero-chart');
      const canvas = element('canvas');
      box.appendChild(canvas);
      s.appendChild(box);
      detail.appendChild(s);
      return canvas;
    }

    // The chosen project's graphs, drawn again from its data (one load at a time).
    async function loadProject() {
      if (state.selected === null) return;
      if (state.loading) { state.again = true; return; }
      state.loading = true;
      const id = state.selected;
      const serverMs = state.serverMs;
      try {
        const [run, stats] = await Promise.all([getJson('/api/projects/' + id + '/run'),
                                                getJson('/api/projects/' + id)]);
        for (const c of Object.values(state.charts)) c.destroy();
        state.charts = {};
        detail.textContent = '';
        detail.appendChild(element('h2', 'ero-project-title', run.name + ' (project ' + id + ')'));
        state.charts.fitness = EroCharts.fitness(section('Fitness',
          'Every individual a faint red mark (Fig. 2.17); blue: the best of each generation; ' +
          'dashed: the best so far; green: the best at the integration check\'s finer step.',
          true), run);
        if (run.morphology) {
          state.charts.morphology = EroCharts.morphology(section('Bodies',
            'The best\'s parts and the mean; the shares of rotors, undulating swimmers, ' +
            'reflection, recursion and the commonest part count (docs/data.md).'), run);
        }
        state.charts.speciation = EroCharts.speciation(section('Species',
          'A row per generation, the population split into its species (Fig. 2.18).', true), run);
        if (run.compatibility) {
          state.charts.compatibility = EroCharts.compatibility(section('Compatibility map',
            EroReport.compatibilityNote(run.compatibility, 'the population now'), 'square'),
            run.compatibility);
        }
        state.charts.efficiency = EroCharts.efficiency(section('Efficiency',
          'Tasks the workers computed at once, sampled every second (Fig. 2.15); gaps are the ' +
          'server between generations.'), stats.activity || []);
        if (run.novelty) {
          state.charts.coverage = EroCharts.coverage(section('Behaviour coverage',
            'The 1 m cells holding a final position, so far (4.3).'), run);
          state.charts.positions = EroCharts.positions(section('Final positions',
            'Every individual\'s final centre of mass from above (Fig. 4.6).'), run, 'x', 'y');
        }
        state.shown.push({project: id, generations: run.generations.generation.length,
                          at_ms: Date.now(), server_ms: serverMs});
        replayControls(id, run);
        problem.hidden = true;
      } catch (e) {
        report(e);
      } finally {
        state.loading = false;
        writeSelfTest();
        if (state.again) { state.again = false; loadProject(); }
      }
    }

    // Events: every project's status when anything changes.
    const events = new EventSource(api('/api/events'));
    events.onopen = () => { connection.textContent = 'live'; connection.className = 'ero-connection ero-live'; };
    events.onerror = () => { connection.textContent = 'reconnecting'; connection.className = 'ero-connection'; };
    events.onmessage = (message) => {
      const data = JSON.parse(message.data);
      const before = new Map(state.projects.map((p) => [Number(p.id), p.generation]));
      state.projects = data.projects;
      state.serverMs = data.server_ms;
      if (state.selected === null && state.projects.length) {
        const running = state.projects.find((p) => p.state === 'PROJECT_RUNNING');
        state.selected = Number((running || state.projects[state.projects.length - 1]).id);
        loadProject();
      } else if (state.selected !== null) {
        const p = state.projects.find((q) => Number(q.id) === state.selected);
        if (p && before.get(state.selected) !== p.generation) loadProject();
      }
      showProjects();
      if (Date.now() - state.lastWorkers > 1000) {
        state.lastWorkers = Date.now();
        showWorkers();
      }
      writeSelfTest();
    };

    // #selftest=PROJECT (the browser tests): the page's load waits on a long poll until the
    // project's generation in progress has finished (and 2.5 s more), and the page keeps what
    // it shows, and when, in <pre id=ero-selftest>.
    const test = /selftest=(\d+)/.exec(global.location.hash);
    let pre = null;
    if (test) {
      pre = element('pre');
      pre.id = 'ero-selftest';
      pre.style.display = 'none';
      document.body.appendChild(pre);
      const frame = element('iframe');
      frame.hidden = true;
      frame.src = api('/api/projects/' + test[1] + '/wait?timeout=60&delay=2.5');
      document.body.appendChild(frame);
    }
    function writeSelfTest() {
      if (!pre) return;
      const charts = {};
      for (const [name, c] of Object.entries(state.charts)) {
        charts[name] = c.data.datasets.map((d) => d.data.length);
      }
      const best = state.charts.fitness ? state.charts.fitness.data.datasets[1].data.map((p) => p.y) : [];
      pre.textContent = JSON.stringify({
        projects: state.projects.map((p) => ({id: Number(p.id), generation: p.generation,
                                              state: p.state})),
        shown: state.shown, charts: charts, best: best,
        workers_rows: workersTable.rows.length - 1,
        replay: state.replay.test,
        compatibility: state.charts.compatibility
          ? EroReport.compatibilityTest(state.charts.compatibility) : null,
        errors: global.eroErrors || [], problem: problem.hidden ? '' : problem.textContent});
    }
    return {state: state};
  }

  global.EroDashboard = {mount: mount};
})(typeof window !== 'undefined' ? window : this);
