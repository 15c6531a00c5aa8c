from flightsim.cli import main

raise SystemExit(main())
