// Placeholder until the GL helpers land; removed then.
